#include <cmath>

#include <Eigen/LU>
#include <fmt/ranges.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/kernel_model.hpp"
#include "pmcal/core/mechanism.hpp"

namespace pmcal {

MechanismModel::~MechanismModel() = default;

namespace {
std::string describe(const Eigen::VectorXd& v, const std::vector<std::string>* names) {
  std::string out;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += names ? fmt::format("{}={}", (*names)[i], v[i]) : fmt::format("{}", v[i]);
  }
  return out;
}
}  // namespace

namespace internal {

void check_vector(const MechanismModel& model, const Eigen::VectorXd& v, int expected,
                  const char* what, const std::vector<std::string>* names) {
  PMCAL_THROW_UNLESS(v.size() == expected, InputError,
                     "{} for mechanism '{}' has {} values, expected {}", what, model.name(),
                     v.size(), expected);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) continue;
    const std::string label = names ? (*names)[i]
                              : std::string(what) == "geometry"
                                  ? model.parameter_info()[i].name
                                  : fmt::format("q{}", i + 1);
    throw InputError(fmt::format("{} for mechanism '{}': {} is not a finite number ({})", what,
                                 model.name(), label, v[i]));
  }
}

void throw_unreachable(const MechanismModel& model, const Eigen::VectorXd& X, int leg) {
  throw WorkspaceError(fmt::format("pose ({}) is outside the workspace of '{}': leg {} cannot reach it",
                                   describe(X, &model.pose_names()), model.name(), leg));
}

void check_default_strokes(const MechanismModel& model) {
  const PoseBox limits = model.joint_limits();
  const Eigen::Index n = model.num_actuators();
  if (limits.lower.size() != n || limits.upper.size() != n)
    throw Error(fmt::format("mechanism kernel '{}' declares {} and {} joint limits for {} actuators",
                            model.name(), limits.lower.size(), limits.upper.size(), n));
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(limits.lower[i] < limits.upper[i]))
      throw Error(fmt::format("mechanism kernel '{}': the stroke of q{} is [{}, {}], not lower < upper",
                              model.name(), i + 1, limits.lower[i], limits.upper[i]));
}

void throw_no_assembly(const MechanismModel& model, const Eigen::VectorXd& q, const char* why) {
  throw WorkspaceError(fmt::format("joint values ({}) have no assembly of '{}': {}",
                                   describe(q, nullptr), model.name(), why));
}

void throw_no_urdf(const MechanismModel& model) {
  throw Error(
      fmt::format("mechanism '{}' does not describe its URDF: its kernel has no Urdf and "
                  "FromUrdf functions (see kernel_model.hpp and docs/urdf.md)",
                  model.name()));
}

Eigen::VectorXd newton_dkm(const MechanismModel& model, const Eigen::VectorXd& xi,
                           const Eigen::VectorXd& q, const Eigen::VectorXd& X_seed) {
  constexpr int kMaxIterations = 50;
  constexpr double kTolerance = 1e-13;  // on the joint residual, in joint units
  Eigen::VectorXd X = X_seed;
  Eigen::VectorXd residual;
  try {
    residual = model.ikm(xi, X) - q;
  } catch (const WorkspaceError& e) {
    throw WorkspaceError(fmt::format("DKM of '{}' cannot start: the seed is unreachable ({})",
                                     model.name(), e.what()));
  }
  for (int it = 0; it < kMaxIterations; ++it) {
    if (residual.lpNorm<Eigen::Infinity>() < kTolerance) return X;
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(model.jacobian(xi, X));
    const Eigen::VectorXd step = -lu.solve(residual);
    PMCAL_THROW_UNLESS(step.allFinite() && std::abs(lu.determinant()) > 1e-300, NumericalError,
                       "DKM of '{}' for joint values ({}): singular Jacobian at pose ({})",
                       model.name(), describe(q, nullptr), describe(X, &model.pose_names()));
    // Step halving keeps the iterate inside the workspace and the residual decreasing.
    double t = 1.0;
    for (; t > 1e-6; t /= 2) {
      const Eigen::VectorXd candidate = X + t * step;
      try {
        const Eigen::VectorXd r = model.ikm(xi, candidate) - q;
        if (r.norm() < residual.norm() || r.lpNorm<Eigen::Infinity>() < kTolerance) {
          X = candidate;
          residual = r;
          break;
        }
      } catch (const WorkspaceError&) {
      }
    }
    if (t <= 1e-6) break;
  }
  PMCAL_THROW_UNLESS(residual.lpNorm<Eigen::Infinity>() < 1e-10, WorkspaceError,
                     "DKM of '{}' did not converge for joint values ({}) from seed ({}): "
                     "joint residual {} after {} iterations",
                     model.name(), describe(q, nullptr), describe(X_seed, &model.pose_names()),
                     residual.lpNorm<Eigen::Infinity>(), kMaxIterations);
  return X;
}

}  // namespace internal

void check_strokes(const MechanismModel& model, const Strokes& strokes, const Eigen::VectorXd& q,
                   const Eigen::VectorXd* X) {
  PMCAL_THROW_UNLESS(strokes.lower.size() == q.size() && strokes.upper.size() == q.size(),
                     InputError, "{} joint values but {} strokes for mechanism '{}'", q.size(),
                     strokes.lower.size(), model.name());
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    if (q[i] >= strokes.lower[i] && q[i] <= strokes.upper[i]) continue;
    const std::string where =
        X ? fmt::format("pose ({})", describe(*X, &model.pose_names())) : std::string("joint vector");
    throw WorkspaceError(fmt::format("{} is outside the workspace of '{}': q{} = {} is outside "
                                     "the actuator stroke [{}, {}]",
                                     where, model.name(), i + 1, q[i], strokes.lower[i],
                                     strokes.upper[i]));
  }
}

Eigen::VectorXd ikm_within_strokes(const MechanismModel& model, const ParameterSet& geometry,
                                   const Eigen::VectorXd& X) {
  const Eigen::VectorXd q = model.ikm(geometry.values(), X);
  check_strokes(model, geometry.strokes(), q, &X);
  return q;
}

std::vector<Eigen::VectorXd> sample_workspace(const MechanismModel& model,
                                              const ParameterSet& geometry, int count,
                                              std::mt19937_64& rng) {
  const PoseBox box = model.workspace_box();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::VectorXd> poses;
  const int max_draws = 1000 * count + 1000;
  for (int draw = 0; draw < max_draws && static_cast<int>(poses.size()) < count; ++draw) {
    Eigen::VectorXd X(model.pose_dim());
    for (int j = 0; j < X.size(); ++j)
      X[j] = box.lower[j] + unit(rng) * (box.upper[j] - box.lower[j]);
    try {
      ikm_within_strokes(model, geometry, X);
      poses.push_back(X);
    } catch (const WorkspaceError&) {
    }
  }
  PMCAL_THROW_UNLESS(static_cast<int>(poses.size()) == count, WorkspaceError,
                     "only {} of {} sampled poses of '{}' are reachable with this geometry",
                     poses.size(), count, model.name());
  return poses;
}

}  // namespace pmcal
