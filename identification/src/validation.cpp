#include "pmcal/identification/validation.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

std::vector<const Sample*> usable(const std::vector<Sample>& samples, std::string_view set,
                                  bool need_board, const char* purpose) {
  std::vector<const Sample*> out;
  for (const Sample* s : select(samples, set))
    if (!need_board || s->board) out.push_back(s);
  PMCAL_THROW_UNLESS(out.size() >= 2, InputError,
                     "pose set '{}' has {} sample(s){}; {} needs at least 2", set, out.size(),
                     need_board ? " with a board pose" : "", purpose);
  return out;
}

/// p_BT of each sample from the DKM, each solve seeded with the previous pose.
std::vector<Eigen::Vector3d> predicted_p_BT(const MechanismModel& model, const Eigen::VectorXd& xi,
                                            const std::vector<const Sample*>& samples,
                                            const Eigen::Vector3d& p_ET) {
  std::vector<Eigen::Vector3d> out;
  Eigen::VectorXd X;
  for (const Sample* s : samples) {
    PMCAL_THROW_UNLESS(s->q.size() == model.num_actuators(), InputError,
                       "image '{}' has {} joint values, mechanism '{}' has {} actuators", s->image,
                       s->q.size(), model.name(), model.num_actuators());
    try {
      X = model.dkm(xi, s->q, X.size() ? &X : nullptr);
    } catch (const WorkspaceError& e) {
      throw WorkspaceError(fmt::format("image '{}' (set '{}'): {}", s->image, s->set, e.what()));
    } catch (const NumericalError& e) {
      throw NumericalError(fmt::format("image '{}' (set '{}'): {}", s->image, s->set, e.what()));
    }
    out.push_back(model.end_effector(xi, X) * p_ET);
  }
  return out;
}

}  // namespace

GapStatistics gap_statistics(const std::vector<double>& values) {
  GapStatistics st;
  st.count = static_cast<int>(values.size());
  if (values.empty()) return st;
  double sum = 0.0, sum2 = 0.0;
  for (double v : values) {
    sum += v;
    sum2 += v * v;
    st.max_abs = std::max(st.max_abs, std::abs(v));
  }
  st.mean = sum / st.count;
  st.rms = std::sqrt(sum2 / st.count);
  return st;
}

DisplacementGaps displacement_gaps(const MechanismModel& model, const Eigen::VectorXd& xi,
                                   const std::vector<Sample>& samples, std::string_view set,
                                   const Eigen::Vector3d& p_ET) {
  const auto used = usable(samples, set, true, "the displacement gaps");
  const auto p_BT = predicted_p_BT(model, xi, used, p_ET);
  DisplacementGaps out;
  std::vector<double> gaps;
  for (std::size_t k = 0; k + 1 < used.size(); ++k) {
    DisplacementGap g;
    g.from = used[k]->image;
    g.to = used[k + 1]->image;
    g.measured = (used[k + 1]->board->X_CT.translation() - used[k]->board->X_CT.translation()).norm();
    g.predicted = (p_BT[k + 1] - p_BT[k]).norm();
    g.gap = g.measured - g.predicted;
    gaps.push_back(g.gap);
    out.pairs.push_back(g);
  }
  out.stats = gap_statistics(gaps);
  return out;
}

Straightness fit_line(const std::vector<Eigen::Vector3d>& points, std::string_view what) {
  PMCAL_THROW_UNLESS(points.size() >= 2, InputError,
                     "{}: {} point(s); a line fit needs at least 2", what, points.size());
  Straightness out;
  out.count = static_cast<int>(points.size());
  for (const auto& p : points) out.point += p;
  out.point /= out.count;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p - out.point) * (p - out.point).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);  // ascending eigenvalues
  const double spread = std::sqrt(std::max(eig.eigenvalues()[2], 0.0) / out.count);
  PMCAL_THROW_UNLESS(spread > 1e-9, InputError,
                     "{}: the points do not move (spread {:.3g} m), so there is no line to fit",
                     what, spread);
  out.direction = eig.eigenvectors().col(2);
  double sum2 = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector3d r = p - out.point;
    const double d = (r - r.dot(out.direction) * out.direction).norm();
    sum2 += d * d;
    out.max = std::max(out.max, d);
  }
  out.rms = std::sqrt(sum2 / out.count);
  return out;
}

Straightness straightness(const MechanismModel& model, const Eigen::VectorXd& xi,
                          const std::vector<Sample>& samples, std::string_view set,
                          const Eigen::Vector3d& p_ET) {
  const auto used = usable(samples, set, false, "the straightness");
  return fit_line(predicted_p_BT(model, xi, used, p_ET), fmt::format("pose set '{}'", set));
}

PredictionErrors prediction_errors(const MechanismModel& model, const Eigen::VectorXd& xi,
                                   const std::vector<Sample>& samples, const Eigen::Isometry3d& X_BC,
                                   std::string_view set, const Eigen::Vector3d& p_ET) {
  const auto used = usable(samples, set, true, "the prediction error");
  const auto p_BT = predicted_p_BT(model, xi, used, p_ET);
  PredictionErrors out;
  std::vector<double> errors;
  for (std::size_t k = 0; k < used.size(); ++k) {
    PredictionError e;
    e.image = used[k]->image;
    e.measured_p_BT = X_BC * used[k]->board->X_CT.translation();
    e.predicted_p_BT = p_BT[k];
    e.error = (e.measured_p_BT - e.predicted_p_BT).norm();
    errors.push_back(e.error);
    out.samples.push_back(e);
  }
  out.stats = gap_statistics(errors);
  return out;
}

}  // namespace pmcal
