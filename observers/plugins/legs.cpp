// The legs observer: each rod's axis line from the two limb edges of its cylinder
// image (eq. 6-7 of Renaud et al. 2004). The rods are predicted from the nominal
// geometry and the approximate camera pose; edges are searched along the normals
// of the predicted limb lines, fitted robustly as lines in normalised coordinates,
// and turned into the axis direction u (eq. 7) and, with the rod radius, its moment.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "pmcal/error.hpp"
#include "pmcal/observer.hpp"

namespace {

using pmcal::ObserverReport;

constexpr double kMinDepth = 0.05;        ///< m: parts nearer the camera plane are not searched
constexpr double kSearchPx = 6.0;         ///< half-window of the edge search along the normal, px
constexpr double kEndMargin = 0.08;       ///< of the rod length, skipped at each end (joints)
constexpr double kSampleSpacingPx = 4.0;  ///< between edge samples along a limb
constexpr int kMinEdgePoints = 8;         ///< per limb, after outlier rejection
constexpr double kMinContrast = 4.0;      ///< grey levels per px, smallest accepted edge gradient
constexpr double kMinSpanPx = 20.0;       ///< the inliers of a limb must span this much
/// Line-offset floor (px) for what residuals cannot show: edge-localisation bias.
constexpr double kEdgeBiasPx = 0.15;

/// Limb planes of a cylinder seen from C (eq. 6): unit normals h1, h2 with
/// h_j . p = r for the axis points p, and h1 x h2 along u.
void limb_planes(const Eigen::Vector3d& A, const Eigen::Vector3d& u, double r, Eigen::Vector3d& h1,
                 Eigen::Vector3d& h2) {
  const Eigen::Vector3d p0 = A - A.dot(u) * u;
  const double d0 = p0.norm();
  const Eigen::Vector3d e1 = p0 / d0, e2 = u.cross(e1);
  const double a = r / d0, b = std::sqrt(1.0 - a * a);
  h1 = a * e1 - b * e2;
  h2 = a * e1 + b * e2;
}

float grey_at(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = img.ptr<uchar>(y0);
  const uchar* r1 = img.ptr<uchar>(y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
                            fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

/// A line n . x = rho in normalised coordinates (n unit), fitted to points.
struct LineFit {
  Eigen::Vector2d n, centre;
  double rho = 0.0;
  double var_offset = 0.0;  ///< of the line's normal offset at `centre`
  double var_angle = 0.0;   ///< of its angle
  std::vector<Eigen::Vector2d> inliers;
  double span = 0.0;  ///< extent of the inliers along the line
};

/// Weighted total least squares.
void tls(const std::vector<Eigen::Vector2d>& x, const std::vector<double>& w, Eigen::Vector2d& n,
         Eigen::Vector2d& centre) {
  double sw = 0.0;
  centre.setZero();
  for (std::size_t i = 0; i < x.size(); ++i) {
    centre += w[i] * x[i];
    sw += w[i];
  }
  centre /= sw;
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (std::size_t i = 0; i < x.size(); ++i)
    S += w[i] * (x[i] - centre) * (x[i] - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(S);
  const Eigen::Vector2d m = eig.eigenvectors().col(0);
  n = m.dot(n) < 0 ? Eigen::Vector2d(-m) : m;
}

/// Robust fit (Huber IRLS, then 3-sigma inliers) of edge points near the predicted
/// line (n0, rho0); `px` is pixels per normalised unit.
std::optional<LineFit> fit_line(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d n,
                                double rho, double gate, double px) {
  std::vector<Eigen::Vector2d> x;
  for (const auto& p : points)
    if (std::abs(n.dot(p) - rho) < gate) x.push_back(p);
  if (static_cast<int>(x.size()) < kMinEdgePoints) return std::nullopt;
  std::vector<double> w(x.size(), 1.0), r(x.size());
  Eigen::Vector2d centre;
  double scale = gate;
  for (int iteration = 0; iteration < 8; ++iteration) {
    tls(x, w, n, centre);
    rho = n.dot(centre);
    for (std::size_t i = 0; i < x.size(); ++i) r[i] = n.dot(x[i]) - rho;
    std::vector<double> a(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) a[i] = std::abs(r[i]);
    std::nth_element(a.begin(), a.begin() + static_cast<long>(a.size() / 2), a.end());
    scale = std::max(1.4826 * a[a.size() / 2], 0.02 / px);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double k = 1.345 * scale;
      w[i] = std::abs(r[i]) <= k ? 1.0 : k / std::abs(r[i]);
    }
  }
  LineFit fit;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::abs(r[i]) < 3.0 * scale) fit.inliers.push_back(x[i]);
  const auto count = static_cast<int>(fit.inliers.size());
  if (count < kMinEdgePoints) return std::nullopt;
  fit.n = n;
  tls(fit.inliers, std::vector<double>(fit.inliers.size(), 1.0), fit.n, fit.centre);
  fit.rho = fit.n.dot(fit.centre);
  const Eigen::Vector2d along(-fit.n.y(), fit.n.x());
  double ss = 0.0, tt = 0.0, tmin = 1e300, tmax = -1e300;
  for (const auto& p : fit.inliers) {
    const double e = fit.n.dot(p) - fit.rho, t = along.dot(p - fit.centre);
    ss += e * e;
    tt += t * t;
    tmin = std::min(tmin, t);
    tmax = std::max(tmax, t);
  }
  const double s2 = std::max(ss / (count - 2), std::pow(0.02 / px, 2));
  fit.var_offset = s2 / count + std::pow(kEdgeBiasPx / px, 2);
  fit.var_angle = s2 / tt;
  fit.span = (tmax - tmin) * px;
  return fit;
}

/// Plane normal h of the line moved by (offset, angle) about its centre, signed as `sign_of`.
Eigen::Vector3d plane_of(const LineFit& f, double offset, double angle,
                         const Eigen::Vector3d& sign_of) {
  const Eigen::Vector2d n = Eigen::Rotation2Dd(angle) * f.n;
  const double rho = n.dot(f.centre + offset * f.n);
  Eigen::Vector3d h(n.x(), n.y(), -rho);
  h.normalize();
  return h.dot(sign_of) < 0 ? Eigen::Vector3d(-h) : h;
}

/// Axis direction (eq. 7) and the axis point nearest C from the two limb planes.
void axis_from_limbs(const Eigen::Vector3d& h1, const Eigen::Vector3d& h2, double r,
                     const Eigen::Vector3d& u_sign, Eigen::Vector3d& u, Eigen::Vector3d& p) {
  u = h1.cross(h2).normalized();
  if (u.dot(u_sign) < 0) u = -u;
  Eigen::Matrix3d M;
  M << h1.transpose(), h2.transpose(), u.transpose();
  p = M.partialPivLu().solve(Eigen::Vector3d(r, r, 0.0));
}

/// Distance from the ray t v (t > 0, v unit) to the segment A + s u, s in [0, L];
/// `t_hit` is the ray parameter of the nearest point.
double ray_segment_distance(const Eigen::Vector3d& v, const Eigen::Vector3d& A,
                            const Eigen::Vector3d& u, double L, double& t_hit) {
  const double b = v.dot(u), d = v.dot(A), e = u.dot(A);
  const double den = 1.0 - b * b;
  double s = den > 1e-12 ? (b * d - e) / den : 0.0;
  s = std::clamp(s, 0.0, L);
  const Eigen::Vector3d q = A + s * u;
  t_hit = std::max(0.0, v.dot(q));
  return (q - t_hit * v).norm();
}

struct PredictedRod {
  Eigen::Vector3d A, B, u;
  double L = 0.0, r = 0.0;
};

class LegsObserver final : public pmcal::Observer {
 public:
  std::string name() const override { return "legs"; }
  bool needs_setup() const override { return true; }

  ObserverReport observe(const pmcal::ObserverContext& c, const cv::Mat& grey,
                         pmcal::Sample& sample, cv::Mat* overlay) const override {
    pmcal::check_observer_image(c, grey, sample);
    PMCAL_THROW_UNLESS(c.model != nullptr && c.setup.has_value(), pmcal::InputError,
                       "image '{}': the legs observer needs the mechanism and the camera pose",
                       sample.image);
    ObserverReport report;
    Eigen::VectorXd X;
    try {
      X = c.model->dkm(c.xi, sample.q);
    } catch (const pmcal::Error& e) {
      report.missing.push_back(
          fmt::format("rods: no nominal pose for these joint values ({})", e.what()));
      return report;
    }
    const std::vector<pmcal::Rod> rods_B = c.model->legs(c.xi, X);
    std::vector<PredictedRod> rods;
    for (const auto& rod : rods_B) {
      PredictedRod p;
      p.A = c.setup->X_CB * rod.A;
      p.B = c.setup->X_CB * rod.B;
      p.L = (p.B - p.A).norm();
      p.u = (p.B - p.A) / p.L;
      p.r = rod.radius;
      rods.push_back(p);
    }
    // The board hides what is behind it and brings edges of its own: predicted
    // from the nominal model, or where the board observer found it.
    const Eigen::Isometry3d X_CT =
        sample.board ? sample.board->X_CT
                     : c.setup->X_CB * c.model->end_effector(c.xi, X) * c.setup->X_ET;
    const Eigen::Vector2d board_min = c.board.top_left_T(), board_max = board_min + c.board.size();
    const double f = 0.5 * (c.camera.K(0, 0) + c.camera.K(1, 1));

    for (std::size_t k = 0; k < rods.size(); ++k) {
      const PredictedRod& rod = rods[k];
      const std::string what = fmt::format("rod {}", k);
      if (rod.A.z() < kMinDepth && rod.B.z() < kMinDepth) {
        report.missing.push_back(what + ": behind the camera");
        continue;
      }
      const Eigen::Vector3d p0 = rod.A - rod.A.dot(rod.u) * rod.u;
      if (p0.norm() < 2.0 * rod.r) {
        report.missing.push_back(what + ": seen end on");
        continue;
      }
      Eigen::Vector3d h_pred[2];
      limb_planes(rod.A, rod.u, rod.r, h_pred[0], h_pred[1]);
      const double t0 = std::max(kEndMargin * rod.L, 3.0 * rod.r), t1 = rod.L - t0;
      if (t1 <= t0) {
        report.missing.push_back(what + ": too short");
        continue;
      }
      const auto a = c.camera.project(rod.A + t0 * rod.u), b = c.camera.project(rod.A + t1 * rod.u);
      const double length_px = a && b ? (*a - *b).norm() : 400.0;
      const int samples = std::clamp(static_cast<int>(length_px / kSampleSpacingPx), 10, 120);

      int in_view = 0, unhidden = 0, total = 0;
      std::vector<Eigen::Vector2d> edges[2];  // normalised
      std::vector<Eigen::Vector2d> edge_pixels;
      for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < samples; ++i) {
          ++total;
          const double t = t0 + (t1 - t0) * (i + 0.5) / samples;
          const Eigen::Vector3d axis = rod.A + t * rod.u;
          const Eigen::Vector3d P = axis - rod.r * h_pred[j];  // on limb j: h_j . P = 0
          if (P.z() < kMinDepth) continue;
          const auto pixel = c.camera.project(P);
          const auto centre = c.camera.project(axis);
          const auto ahead = c.camera.project(P + 1e-3 * rod.u);
          if (!pixel || !centre || !ahead) continue;
          const double border = kSearchPx + 2.0;
          if (pixel->x() < border || pixel->y() < border ||
              pixel->x() > c.camera.width - 1 - border || pixel->y() > c.camera.height - 1 - border)
            continue;
          ++in_view;
          // Hidden: another rod or the board within the search window of this ray.
          const double depth = P.norm();
          const Eigen::Vector3d v = P / depth;
          const double margin = (kSearchPx + 1.0) * depth / f;
          bool hidden = false;
          for (std::size_t m = 0; m < rods.size() && !hidden; ++m) {
            if (m == k) continue;
            double t_hit = 0.0;
            hidden = ray_segment_distance(v, rods[m].A, rods[m].u, rods[m].L, t_hit) <
                     rods[m].r + margin;
          }
          if (!hidden) {
            const Eigen::Vector3d v_T = X_CT.linear().transpose() * v,
                                  o_T = X_CT.inverse().translation();
            if (std::abs(v_T.z()) > 1e-9) {
              const double s = -o_T.z() / v_T.z();
              const Eigen::Vector3d hit = o_T + s * v_T;
              const double mt = margin * s / depth;
              hidden = s > 0 && hit.x() > board_min.x() - mt && hit.x() < board_max.x() + mt &&
                       hit.y() > board_min.y() - mt && hit.y() < board_max.y() + mt;
            }
          }
          if (hidden) continue;
          ++unhidden;
          // Search along the image normal, outward, within the window (inward: at
          // most to 80 % of the apparent width, never to the other limb).
          Eigen::Vector2d tangent = (*ahead - *pixel).normalized();
          Eigen::Vector2d normal(-tangent.y(), tangent.x());
          if (normal.dot(*pixel - *centre) < 0) normal = -normal;
          const double half_width = (*pixel - *centre).norm();
          const int inward = std::max(
              2, std::min(static_cast<int>(kSearchPx), static_cast<int>(1.6 * half_width)));
          const int outward = static_cast<int>(kSearchPx);
          float profile[64];
          const int count = inward + outward + 1;
          for (int s = 0; s < count; ++s) {
            const Eigen::Vector2d q = *pixel + (s - inward) * normal;
            profile[s] = grey_at(grey, q.x(), q.y());
          }
          int best = -1;
          float best_g = static_cast<float>(kMinContrast);
          for (int s = 1; s + 1 < count; ++s) {
            const float g = std::abs(profile[s + 1] - profile[s - 1]) * 0.5f;
            if (g > best_g) {
              best_g = g;
              best = s;
            }
          }
          if (best < 2 || best > count - 3) continue;  // at the window's border: not a peak
          const double gm = std::abs(profile[best] - profile[best - 2]) * 0.5;
          const double gp = std::abs(profile[best + 2] - profile[best]) * 0.5;
          const double den = gm - 2.0 * best_g + gp;
          const double offset = den < 0 ? 0.5 * (gm - gp) / den : 0.0;
          const Eigen::Vector2d edge = *pixel + (best - inward + offset) * normal;
          edges[j].push_back(c.camera.normalised(edge));
          edge_pixels.push_back(edge);
        }
      }
      const int needed = 2 * kMinEdgePoints;
      if (unhidden < needed) {
        report.missing.push_back(
            what + (total - in_view >= in_view - unhidden ? ": out of view" : ": hidden"));
        continue;
      }
      std::optional<LineFit> fits[2];
      for (int j = 0; j < 2; ++j) {
        const Eigen::Vector3d& h = h_pred[j];
        const double nn = h.head<2>().norm();
        fits[j] = fit_line(edges[j], h.head<2>() / nn, -h.z() / nn, (kSearchPx + 1.0) / f, f);
      }
      if (!fits[0] || !fits[1] || fits[0]->span < kMinSpanPx || fits[1]->span < kMinSpanPx) {
        report.missing.push_back(
            fmt::format("{}: too few edge points ({} and {} of {} searched)", what,
                        fits[0] ? fits[0]->inliers.size() : edges[0].size(),
                        fits[1] ? fits[1]->inliers.size() : edges[1].size(), total));
        continue;
      }
      // Eq. 7 and the axis point nearest C; covariance by numerical derivatives
      // with respect to each line's offset and angle about its centre.
      const auto solve = [&](const Eigen::Vector4d& d, Eigen::Vector3d& u, Eigen::Vector3d& p) {
        const Eigen::Vector3d h1 = plane_of(*fits[0], d[0], d[1], h_pred[0]);
        const Eigen::Vector3d h2 = plane_of(*fits[1], d[2], d[3], h_pred[1]);
        axis_from_limbs(h1, h2, rod.r, rod.u, u, p);
      };
      Eigen::Vector3d u, p;
      solve(Eigen::Vector4d::Zero(), u, p);
      Eigen::Matrix<double, 6, 4> J;
      const Eigen::Vector4d var(fits[0]->var_offset, fits[0]->var_angle, fits[1]->var_offset,
                                fits[1]->var_angle);
      for (int i = 0; i < 4; ++i) {
        const double step = 1e-3 * std::sqrt(var[i]);
        Eigen::Vector4d d = Eigen::Vector4d::Zero();
        Eigen::Vector3d up, pp, um, pm;
        d[i] = step;
        solve(d, up, pp);
        d[i] = -step;
        solve(d, um, pm);
        J.block<3, 1>(0, i) = (up - um) / (2 * step);
        J.block<3, 1>(3, i) = (pp - pm) / (2 * step);
      }
      const Eigen::Matrix<double, 6, 6> cov = J * var.asDiagonal() * J.transpose();
      const double var_u = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov.topLeftCorner<3, 3>())
                               .eigenvalues()(2);
      const double var_p =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov.bottomRightCorner<3, 3>())
              .eigenvalues()(2);
      if (!u.allFinite() || !p.allFinite() || !std::isfinite(var_u + var_p) || p.z() <= 0) {
        report.missing.push_back(what + ": edges give no valid axis");
        continue;
      }
      if (std::acos(std::clamp(u.dot(rod.u), -1.0, 1.0)) > 0.2) {
        report.missing.push_back(what + ": edges disagree with the prediction");
        continue;
      }
      pmcal::RodObservation obs;
      obs.rod = static_cast<int>(k);
      obs.u_C = u;
      obs.m_C = p.cross(u);
      obs.sigma_u = std::max(std::sqrt(var_u), 1e-9);
      obs.sigma_m = std::max(std::sqrt(var_p), 1e-9);
      sample.rods.push_back(obs);

      if (overlay != nullptr) {
        for (const auto& e : edge_pixels)
          cv::circle(*overlay, cv::Point2d(e.x(), e.y()), 1, cv::Scalar(0, 255, 255), -1);
        // The measured axis between the points nearest the predicted ends.
        const auto end_px = [&](const Eigen::Vector3d& E) {
          return c.camera.project(p + (E - p).dot(u) * u);
        };
        const auto pa = end_px(rod.A + t0 * rod.u), pb = end_px(rod.A + t1 * rod.u);
        if (pa && pb)
          cv::line(*overlay, cv::Point2d(pa->x(), pa->y()), cv::Point2d(pb->x(), pb->y()),
                   cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
      }
    }
    return report;
  }
};

}  // namespace

PMCAL_OBSERVER_PLUGIN(LegsObserver, "legs", "1.0.0",
                      "Rod axis lines from the two limb edges of each cylinder (eq. 6-7)")
