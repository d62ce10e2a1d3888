#include "pmcal/identification/outliers.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

double median(std::vector<double> v) {
  assert(!v.empty());
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

}  // namespace

std::vector<std::string> board_outlier_warnings(const MechanismModel& model,
                                                const Eigen::VectorXd& xi, const Setup& setup,
                                                const Dataset& data, double k) {
  const Eigen::Vector3d p_ET = setup.X_ET.translation();
  std::vector<std::size_t> rows;
  std::vector<double> errors, distances;  // whitened (sd units) and in metres
  for (std::size_t r = 0; r < data.samples.size(); ++r) {
    const Sample& s = data.samples[r];
    if (!s.board) continue;
    try {
      const Eigen::VectorXd X = model.dkm(xi, s.q);
      const Eigen::Vector3d p_BT = model.end_effector(xi, X) * p_ET;
      const Eigen::Vector3d d_C = s.board->X_CT.translation() - setup.X_CB * p_BT;
      // Whitened by the board position's own covariance: far boards are measured worse.
      const Eigen::Matrix3d S = board_covariance(*s.board).topLeftCorner<3, 3>();
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(S);
      const double z = std::sqrt(d_C.dot(ldlt.solve(d_C)));
      if (ldlt.info() != Eigen::Success || !std::isfinite(z)) continue;
      rows.push_back(r);
      errors.push_back(z);
      distances.push_back(d_C.norm());
    } catch (const Error&) {
      // A row the geometry cannot assemble: check_dataset_rows names those before the fit.
    }
  }
  std::vector<std::string> out;
  if (errors.size() < 5) return out;  // too few for a robust spread
  const double m = median(errors);
  std::vector<double> deviations;
  for (const double e : errors) deviations.push_back(std::abs(e - m));
  const double robust_sd = 1.4826 * median(deviations);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Sample& s = data.samples[rows[i]];
    // kChi3 (the chi distribution's 99.99 % point for 3 dof) keeps noise-level rows quiet
    // when the rows agree so well that the robust sd is tiny.
    constexpr double kChi3 = 4.6;
    if (errors[i] - m <= k * robust_sd || errors[i] <= kChi3) continue;
    out.push_back(fmt::format(
        "{} (set '{}'): the board is {:.2f} mm from the identified model's prediction, {:.1f} of "
        "its sd (median of the rows {:.1f}, robust sd {:.2f}): a gross outlier (a wrong encoder "
        "value or a misread board?)",
        joint_row(data, rows[i]), s.set, 1e3 * distances[i], errors[i], m, robust_sd));
  }
  return out;
}

}  // namespace pmcal
