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

/// Huber IRLS from the line (n, rho): the points' residuals `r` and their robust scale.
double huber_irls(const std::vector<Eigen::Vector2d>& x, Eigen::Vector2d& n, double& rho,
                  double gate, double px, std::vector<double>& r) {
  std::vector<double> w(x.size(), 1.0);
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
      const double k = 1.345 * scale;
      w[i] = std::abs(r[i]) <= k ? 1.0 : k / std::abs(r[i]);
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
  const double scale = huber_irls(x, n, rho, gate, px, r);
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
