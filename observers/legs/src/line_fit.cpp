#include "pmcal/observers/legs/line_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace pmcal::legs {

void total_least_squares(const std::vector<Eigen::Vector2d>& x, const std::vector<double>& w,
                         Eigen::Vector2d& n, Eigen::Vector2d& centre) {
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

namespace {

constexpr double kConsensusPx = 0.5;  ///< RANSAC inlier band, px

/// Start weights: 1 for the points within kConsensusPx of the line through two of them
/// that has most (pairs at least a third of the points apart, in order found), 0 else.
std::vector<double> consensus_weights(const std::vector<Eigen::Vector2d>& x, double px) {
  const std::size_t n = x.size(), gap = std::max<std::size_t>(1, n / 3);
  const std::size_t stride = std::max<std::size_t>(1, n * n / 2000);
  std::vector<double> w(n, 1.0);
  std::size_t best = 0;
  for (std::size_t pair = 0, i = 0; i < n; ++i)
    for (std::size_t j = i + gap; j < n; ++j, ++pair) {
      if (pair % stride != 0) continue;
      const Eigen::Vector2d d = x[j] - x[i];
      if (d.norm() * px < 2.0) continue;
      const Eigen::Vector2d m = Eigen::Vector2d(-d.y(), d.x()).normalized();
      std::size_t count = 0;
      for (const auto& p : x) count += std::abs(m.dot(p - x[i])) * px < kConsensusPx;
      if (count <= best) continue;
      best = count;
      for (std::size_t k = 0; k < n; ++k) w[k] = std::abs(m.dot(x[k] - x[i])) * px < kConsensusPx;
    }
  return w;
}

/// Tukey biweight IRLS from the consensus line (redescending: a run of edges beside the
/// limb gets no weight), the scale from the residuals' MAD: the points' residuals `r`
/// and their robust scale.
double tukey_irls(const std::vector<Eigen::Vector2d>& x, Eigen::Vector2d& n, double& rho,
                  double gate, double px, std::vector<double>& r) {
  std::vector<double> w = consensus_weights(x, px);
  r.resize(x.size());
  Eigen::Vector2d centre;
  double scale = gate;
  for (int iteration = 0; iteration < 8; ++iteration) {
    total_least_squares(x, w, n, centre);
    rho = n.dot(centre);
    for (std::size_t i = 0; i < x.size(); ++i) r[i] = n.dot(x[i]) - rho;
    std::vector<double> a(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) a[i] = std::abs(r[i]);
    std::nth_element(a.begin(), a.begin() + static_cast<long>(a.size() / 2), a.end());
    scale = std::max(1.4826 * a[a.size() / 2], 0.02 / px);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double e = r[i] / (4.685 * scale);
      w[i] = std::abs(e) < 1.0 ? (1 - e * e) * (1 - e * e) : 0.0;
    }
  }
  return scale;
}

}  // namespace

std::optional<LineFit> fit_line(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d n,
                                double rho, double gate, double px) {
  std::vector<Eigen::Vector2d> x;
  for (const auto& p : points)
    if (std::abs(n.dot(p) - rho) < gate) x.push_back(p);
  if (static_cast<int>(x.size()) < kMinEdgePoints) return std::nullopt;
  std::vector<double> r;
  const double scale = tukey_irls(x, n, rho, gate, px, r);
  LineFit fit;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::abs(r[i]) < 3.0 * scale) fit.inliers.push_back(x[i]);
  const auto count = static_cast<int>(fit.inliers.size());
  if (count < kMinEdgePoints) return std::nullopt;
  fit.n = n;
  total_least_squares(fit.inliers, std::vector<double>(fit.inliers.size(), 1.0), fit.n,
                      fit.centre);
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

}  // namespace pmcal::legs
