// Limb geometry (eq. 6-7) against independent constructions: the cylinder's surface
// sampled and tested against the limb planes, the axis point nearest C by projection,
// and image lines through their points.
#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "pmcal/observers/legs/limbs.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal::legs;

namespace {

struct Cylinder {
  Eigen::Vector3d A, u;
  double r;
};

/// A rod 1 to 3 m in front of C, any direction not within 0.2 rad of the view.
Cylinder random_cylinder(std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Cylinder c;
  c.A = Eigen::Vector3d(0.5 * uni(rng), 0.5 * uni(rng), 2.0 + uni(rng));
  do {
    c.u = Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
  } while (c.u.norm() < 0.1 || std::abs(c.u.normalized().dot(c.A.normalized())) > 0.98);
  c.u.normalize();
  c.r = 0.005 + 0.03 * (0.5 + 0.5 * uni(rng));
  return c;
}

/// An orthonormal pair across u.
void across(const Eigen::Vector3d& u, Eigen::Vector3d& w1, Eigen::Vector3d& w2) {
  w1 = u.unitOrthogonal();
  w2 = u.cross(w1);
}

}  // namespace

TEST_CASE("limb planes: through C, tangent to the cylinder, the cylinder on their positive side") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Cylinder c = random_cylinder(rng);
    Eigen::Vector3d h[2];
    limb_planes(c.A, c.u, c.r, h[0], h[1]);
    Eigen::Vector3d w1, w2;
    across(c.u, w1, w2);
    for (int j = 0; j < 2; ++j) {
      CHECK(h[j].norm() == Approx(1.0).epsilon(1e-12));
      CHECK(std::abs(h[j].dot(c.u)) < 1e-12);  // the plane holds the axis direction
      // Every surface point Q = A + t u + r (cos a w1 + sin a w2) has h . Q >= 0, and
      // the smallest is 0: the plane through C touches the cylinder along a line.
      double least = 1e9;
      for (int k = 0; k < 20000; ++k) {
        const double a = 2 * M_PI * k / 20000;
        for (const double t : {-0.3, 0.0, 0.4}) {
          const Eigen::Vector3d Q = c.A + t * c.u + c.r * (std::cos(a) * w1 + std::sin(a) * w2);
          least = std::min(least, h[j].dot(Q));
        }
      }
      CHECK(least >= -1e-12);
      CHECK(least < c.r * (1 - std::cos(2 * M_PI / 20000)) + 1e-12);
    }
    // Two distinct planes, crossing along u (eq. 7).
    CHECK((h[0] - h[1]).norm() > 1e-6);
    CHECK(h[0].cross(h[1]).normalized().cross(c.u).norm() < 1e-9);
  }
}

TEST_CASE("axis from limb planes: the cylinder's axis back, and the point nearest C") {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Cylinder c = random_cylinder(rng);
    Eigen::Vector3d h1, h2, u, p;
    limb_planes(c.A, c.u, c.r, h1, h2);
    axis_from_limbs(h1, h2, c.r, c.u, u, p);
    CHECK((u - c.u).norm() < 1e-9);
    const Eigen::Vector3d nearest = c.A - c.A.dot(c.u) * c.u;  // projection of C on the axis
    CHECK((p - nearest).norm() < 1e-9 * nearest.norm());
    // The sign follows u_sign; the point does not.
    axis_from_limbs(h1, h2, c.r, -c.u, u, p);
    CHECK((u + c.u).norm() < 1e-9);
    CHECK((p - nearest).norm() < 1e-9 * nearest.norm());
  }
}

TEST_CASE("limb plane of an image line: holds the line's points, moved and turned") {
  const Eigen::Vector2d n0 = Eigen::Vector2d(0.6, -0.8);
  const Eigen::Vector2d centre(0.1, 0.05);
  const Eigen::Vector3d sign_of(0.0, 0.0, 1.0);
  for (const double offset : {0.0, 1e-3, -2e-3})
    for (const double angle : {0.0, 0.01, -0.2}) {
      const Eigen::Vector3d h = limb_plane_of_line(n0, centre, offset, angle, sign_of);
      CHECK(h.norm() == Approx(1.0).epsilon(1e-12));
      CHECK(h.dot(sign_of) >= 0.0);
      // The moved line passes through centre + offset n0, along n0 turned by angle + 90 deg.
      const Eigen::Vector2d through = centre + offset * n0;
      const Eigen::Vector2d along = Eigen::Rotation2Dd(angle + M_PI / 2) * n0;
      for (const double t : {-0.5, 0.0, 0.3}) {
        const Eigen::Vector2d x = through + t * along;
        CHECK(std::abs(h.dot(x.homogeneous())) < 1e-12);
      }
    }
}

TEST_CASE("limb planes from the image lines of projected limb points: eq. 7 round trip") {
  // The image line of each limb through two of its points, found as the surface points
  // whose viewing ray grazes the cylinder (the least h . Q of a fine sampling).
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Cylinder c = random_cylinder(rng);
    Eigen::Vector3d h[2];
    limb_planes(c.A, c.u, c.r, h[0], h[1]);
    Eigen::Vector3d w1, w2;
    across(c.u, w1, w2);
    Eigen::Vector3d plane[2];
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d x[2];
      for (int e = 0; e < 2; ++e) {
        // On the ring at t, the silhouette point: where the ray from C is tangent, i.e.
        // the surface normal is orthogonal to the ray: n . Q = 0 with n = (Q - axis) / r.
        const Eigen::Vector3d axis = c.A + (e == 0 ? -0.2 : 0.3) * c.u;
        double best = 1e9;
        Eigen::Vector3d Q_best;
        for (int k = 0; k < 200000; ++k) {
          const double a = 2 * M_PI * k / 200000;
          const Eigen::Vector3d n = std::cos(a) * w1 + std::sin(a) * w2;
          const Eigen::Vector3d Q = axis + c.r * n;
          const double tangency = std::abs(n.dot(Q.normalized()));
          // Of the two silhouette points, the one on limb j's side.
          if (tangency < best && n.dot(h[j]) < 0) {
            best = tangency;
            Q_best = Q;
          }
        }
        x[e] = Q_best.hnormalized();
      }
      plane[j] = x[0].homogeneous().cross(x[1].homogeneous()).normalized();
      if (plane[j].dot(h[j]) < 0) plane[j] = -plane[j];
    }
    Eigen::Vector3d u, p;
    axis_from_limbs(plane[0], plane[1], c.r, c.u, u, p);
    const Eigen::Vector3d nearest = c.A - c.A.dot(c.u) * c.u;
    // The sampling's angular step (3e-5 rad) puts the points r 3e-5 off: the direction
    // comes back to a few mrad (the planes are nearly parallel), the point to its range
    // times that.
    CHECK((plane[0] - h[0]).norm() < 1e-4);
    CHECK((plane[1] - h[1]).norm() < 1e-4);
    CHECK(std::acos(std::min(1.0, u.dot(c.u))) < 0.02);
    CHECK((p - nearest).norm() < 0.02 * nearest.norm());
  }
}
