// Line and axis assembly: known lines in, the same lines out; the line fit's angle
// variance and the axis covariance (eq. 7 through numerical derivatives) against the
// Monte Carlo spread of what they describe.
#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "pmcal/observers/legs/axis.hpp"
#include "pmcal/observers/legs/limbs.hpp"
#include "pmcal/observers/legs/line_fit.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal::legs;

namespace {

constexpr double kF = 800.0;

/// Points along the line n . x = rho (normalised), `count` over `length_px`, with
/// Gaussian noise of `noise_px` across it, and `outliers` of them 3 px off.
std::vector<Eigen::Vector2d> points_on(const Eigen::Vector2d& n, double rho, int count,
                                       double length_px, double noise_px, int outliers,
                                       std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::Vector2d along(-n.y(), n.x()), foot = rho * n + 0.02 * along;
  std::vector<Eigen::Vector2d> x;
  for (int i = 0; i < count; ++i) {
    const double t = (i / (count - 1.0) - 0.5) * length_px / kF;
    const double e = (i % 7 == 3 && outliers-- > 0 ? 3.0 : noise_px * gauss(rng)) / kF;
    x.push_back(foot + t * along + e * n);
  }
  return x;
}

}  // namespace

TEST_CASE("fit_line: the line back, outliers rejected, refusals") {
  std::mt19937 rng(1);
  const Eigen::Vector2d n = Eigen::Vector2d(0.3, 0.9).normalized();
  const double rho = 0.12;
  const auto x = points_on(n, rho, 40, 160, 0.0, 4, rng);
  // Predicted 1 px off and slightly turned; gated at 7 px.
  const Eigen::Vector2d n0 = Eigen::Rotation2Dd(0.003) * n;
  const auto fit = fit_line(x, n0, rho + 1.0 / kF, 7.0 / kF, kF);
  REQUIRE(fit);
  CHECK(fit->inliers.size() == 36u);
  CHECK((fit->n - n).norm() < 1e-12);
  CHECK(std::abs(fit->rho - rho) * kF < 1e-9);
  CHECK(fit->span == Approx(160.0 * 39 / 39).epsilon(0.03));
  // With no noise the variance is its floors': 0.02 px of residual, the edge bias.
  CHECK(fit->var_offset * kF * kF ==
        Approx(0.02 * 0.02 / 36 + kEdgeBiasPx * kEdgeBiasPx).epsilon(1e-9));
  // Too few points near the prediction: refused.
  CHECK_FALSE(fit_line(std::vector<Eigen::Vector2d>(x.begin(), x.begin() + 7), n, rho, 7.0 / kF, kF));
  CHECK_FALSE(fit_line(x, n, rho + 20.0 / kF, 7.0 / kF, kF));
}

TEST_CASE("fit_line: its offset and angle variances against the Monte Carlo spread") {
  std::mt19937 rng(2);
  const Eigen::Vector2d n(1.0, 0.0);
  const double noise = 0.3;  // px
  double so = 0, so2 = 0, sa = 0, sa2 = 0, var_angle = 0, var_offset = 0;
  const int trials = 400;
  for (int k = 0; k < trials; ++k) {
    const auto fit = fit_line(points_on(n, 0.05, 30, 120, noise, 0, rng), n, 0.05, 7.0 / kF, kF);
    REQUIRE(fit);
    // Offset (at the points' centre, as the line's variance is) and angle.
    const Eigen::Vector2d centre(0.05, 0.02);  // of the points, on the true line
    const double offset = (fit->rho - fit->n.dot(centre)) * kF;
    const double angle = std::atan2(fit->n.y(), fit->n.x());
    so += offset;
    so2 += offset * offset;
    sa += angle;
    sa2 += angle * angle;
    var_angle += fit->var_angle / trials;
    var_offset += (fit->var_offset - std::pow(kEdgeBiasPx / kF, 2)) * kF * kF / trials;
  }
  const double sd_offset = std::sqrt(so2 / trials - std::pow(so / trials, 2));
  const double sd_angle = std::sqrt(sa2 / trials - std::pow(sa / trials, 2));
  // Expected (independently): offset sd noise / sqrt(30); angle sd noise / sqrt(sum t^2).
  CHECK(sd_offset == Approx(noise / std::sqrt(30.0)).epsilon(0.15));
  CHECK(std::sqrt(var_offset) == Approx(sd_offset).epsilon(0.15));
  CHECK(std::sqrt(var_angle) == Approx(sd_angle).epsilon(0.15));
}

TEST_CASE("assemble_axis: the limb lines of a known cylinder give its axis back") {
  const Eigen::Vector3d A(-0.2, 0.1, 2.0), u = Eigen::Vector3d(1.0, 0.3, 0.2).normalized();
  const double r = 0.01;
  Eigen::Vector3d h[2];
  limb_planes(A, u, r, h[0], h[1]);
  LineFit l[2];
  for (int j = 0; j < 2; ++j) {
    const double nn = h[j].head<2>().norm();
    l[j].n = h[j].head<2>() / nn;
    l[j].rho = -h[j].z() / nn;
    l[j].centre = l[j].rho * l[j].n + 0.05 * Eigen::Vector2d(-l[j].n.y(), l[j].n.x());
  }
  const Eigen::Matrix4d cov = Eigen::Vector4d(1e-8, 1e-6, 1e-8, 1e-6).asDiagonal();
  const AxisEstimate axis = assemble_axis(l[0], l[1], h, r, u, cov, kF);
  CHECK((axis.u - u).norm() < 1e-9);
  const Eigen::Vector3d nearest = A - A.dot(u) * u;
  CHECK((axis.p - nearest).norm() < 1e-9);
  const pmcal::RodObservation obs = rod_observation(3, axis);
  CHECK(obs.rod == 3);
  CHECK((*obs.m_C - nearest.cross(u)).norm() < 1e-9);
  pmcal::RodObservation dir = obs;
  direction_only(dir);
  CHECK_FALSE(dir.m_C);
  CHECK(dir.covariance->topLeftCorner<3, 3>().isApprox(4.0 * obs.covariance->topLeftCorner<3, 3>()));
  CHECK(dir.covariance->bottomRows<3>().isZero());
}

TEST_CASE("assemble_axis: covariance of (u, p) and of (u, m) against Monte Carlo") {
  // Lines perturbed with the covariance given (plus the width bias, as assemble_axis adds),
  // the axis solved for each: its sample covariance against the one reported.
  const Eigen::Vector3d A(-0.3, -0.05, 1.5), u = Eigen::Vector3d(1.0, 0.2, 0.5).normalized();
  const double r = 0.02;
  Eigen::Vector3d h[2];
  limb_planes(A, u, r, h[0], h[1]);
  LineFit l[2];
  for (int j = 0; j < 2; ++j) {
    const double nn = h[j].head<2>().norm();
    l[j].n = h[j].head<2>() / nn;
    l[j].rho = -h[j].z() / nn;
    l[j].centre = l[j].rho * l[j].n;
  }
  // 0.05 px offsets and 0.2 mrad angles (line centres at the foot of the normal): small
  // enough for the second-order terms to stay under 1e-3 of the variances.
  const double so = 0.05 / kF, sa = 2e-4;
  Eigen::Matrix4d cov = Eigen::Vector4d(so * so, sa * sa, so * so, sa * sa).asDiagonal();
  cov(0, 2) = cov(2, 0) = 0.3 * so * so;  // correlated offsets
  const AxisEstimate axis = assemble_axis(l[0], l[1], h, r, u, cov, kF);
  const pmcal::RodObservation obs = rod_observation(0, axis);
  // Plus the width bias: both line normals point into the rod, so equal offsets (1, 0, 1, 0)
  // change its apparent width, hence the range.
  const Eigen::Vector4d width(1, 0, 1, 0);
  const Eigen::Matrix4d cov_mc =
      cov + std::pow(kWidthBiasPx / kF, 2) * width * width.transpose();
  std::mt19937 rng(4);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int trials = 4000;
  Eigen::Matrix<double, 6, 6> S_up = Eigen::Matrix<double, 6, 6>::Zero(),
                              S_um = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix4d L = cov_mc.llt().matrixL();
  for (int k = 0; k < trials; ++k) {
    Eigen::Vector4d d;
    for (int i = 0; i < 4; ++i) d[i] = gauss(rng);
    d = L * d;
    Eigen::Vector3d hh[2];
    for (int j = 0; j < 2; ++j) {
      // The line moved by (offset, angle) about its centre, its plane by hand.
      const Eigen::Vector2d n = Eigen::Rotation2Dd(d[2 * j + 1]) * l[j].n;
      const Eigen::Vector2d through = l[j].centre + d[2 * j] * l[j].n;
      hh[j] = Eigen::Vector3d(n.x(), n.y(), -n.dot(through)).normalized();
      if (hh[j].dot(h[j]) < 0) hh[j] = -hh[j];
    }
    Eigen::Vector3d uu, pp;
    axis_from_limbs(hh[0], hh[1], r, u, uu, pp);
    Eigen::Matrix<double, 6, 1> e_up, e_um;
    e_up << uu - axis.u, pp - axis.p;
    e_um << uu - axis.u, pp.cross(uu) - *obs.m_C;
    S_up += e_up * e_up.transpose() / trials;
    S_um += e_um * e_um.transpose() / trials;
  }
  // Compared along the reported covariance's principal directions (rank 4): the variance
  // along each within 10 % (Monte Carlo: ~2 % at 4000 draws; the width bias adds < 1 %).
  const auto compare = [&](const Eigen::Matrix<double, 6, 6>& reported,
                           const Eigen::Matrix<double, 6, 6>& sampled) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(reported);
    const double largest = eig.eigenvalues()(5);
    for (int i = 0; i < 6; ++i) {
      const Eigen::Matrix<double, 6, 1> e = eig.eigenvectors().col(i);
      const double rep = eig.eigenvalues()(i), mc = e.dot(sampled * e);
      INFO("direction " << i << ": reported " << rep << ", sampled " << mc);
      if (rep > 1e-6 * largest)
        CHECK(mc == Approx(rep).epsilon(0.1));
      else
        CHECK(mc < 1e-3 * largest);
    }
  };
  compare(axis.cov, S_up);
  compare(*obs.covariance, S_um);
  CHECK(axis.var_u == Approx(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                 S_up.topLeftCorner<3, 3>()).eigenvalues()(2))
                          .epsilon(0.1));
}
