#include "pmcal/identification/simulate.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/so3.hpp"

namespace pmcal {

namespace {
constexpr double kSigmaFloor = 1e-9;  // weights stay finite for noise-free data

}  // namespace

Sample observe(const MechanismModel& model, const Eigen::VectorXd& xi, const Setup& setup,
               const Eigen::VectorXd& q, const std::string& set, const NoiseLevels& noise) {
  Sample sample;
  sample.set = set;
  sample.q = q;
  const Eigen::VectorXd X = model.dkm(xi, q);
  BoardObservation board;
  board.X_CT = setup.X_CB * model.end_effector(xi, X) * setup.X_ET;
  board.sigma << Eigen::Vector3d::Constant(std::max(noise.board_position, kSigmaFloor)),
      Eigen::Vector3d::Constant(std::max(noise.board_angle, kSigmaFloor));
  sample.board = board;
  const std::vector<Rod> rods = model.legs(xi, X);
  for (std::size_t k = 0; k < rods.size(); ++k) {
    const Eigen::Vector3d A_C = setup.X_CB * rods[k].A, B_C = setup.X_CB * rods[k].B;
    RodObservation rod;
    rod.rod = static_cast<int>(k);
    rod.u_C = (B_C - A_C).normalized();
    rod.m_C = A_C.cross(rod.u_C);
    rod.sigma_u = std::max(noise.leg_direction, kSigmaFloor);
    rod.sigma_m = std::max(noise.leg_moment, kSigmaFloor);
    sample.rods.push_back(rod);
  }
  return sample;
}

std::vector<Sample> predicted_samples(const MechanismModel& model, const Eigen::VectorXd& xi,
                                      const Setup& setup, const std::vector<const Sample*>& recorded) {
  std::vector<Sample> out;
  for (const Sample* s : recorded) {
    const Sample ideal = observe(model, xi, setup, s->q, s->set);
    Sample p = *s;
    if (p.board) p.board->X_CT = ideal.board->X_CT;
    for (RodObservation& rod : p.rods) {
      PMCAL_THROW_UNLESS(rod.rod >= 0 && rod.rod < static_cast<int>(ideal.rods.size()), InputError,
                         "image '{}': rod {} does not exist (mechanism '{}' has {} rods)", s->image,
                         rod.rod, model.name(), ideal.rods.size());
      rod.u_C = ideal.rods[rod.rod].u_C;
      if (rod.m_C) rod.m_C = ideal.rods[rod.rod].m_C;
    }
    out.push_back(std::move(p));
  }
  return out;
}

void add_noise(Sample& sample, const NoiseLevels& noise, std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const auto draw = [&](double sigma) {
    return Eigen::Vector3d(sigma * gauss(rng), sigma * gauss(rng), sigma * gauss(rng));
  };
  if (sample.board) {
    Eigen::Isometry3d& X_CT = sample.board->X_CT;
    X_CT.translation() += draw(noise.board_position);
    X_CT.linear() = exp_so3(draw(noise.board_angle)) * Eigen::Matrix3d(X_CT.linear());
  }
  for (RodObservation& rod : sample.rods) {
    // Move the line's point nearest the camera centre across the line, then tilt
    // the line about it (the noise model of frame_terms.hpp).
    const auto across = [&](double sigma) {
      Eigen::Vector3d v = draw(sigma);
      return Eigen::Vector3d(v - v.dot(rod.u_C) * rod.u_C);
    };
    const Eigen::Vector3d p_C = rod.m_C ? Eigen::Vector3d(rod.u_C.cross(*rod.m_C) + across(noise.leg_moment))
                                        : Eigen::Vector3d::Zero();
    rod.u_C = (exp_so3(across(noise.leg_direction)) * rod.u_C).normalized();
    if (rod.m_C) rod.m_C = p_C.cross(rod.u_C);
  }
}

std::vector<Eigen::VectorXd> rotation_set(const MechanismModel& model, const ParameterSet& geometry,
                                          const Eigen::VectorXd& X_centre, int rotation,
                                          int count) {
  const PoseBox box = model.workspace_box();
  std::vector<Eigen::VectorXd> joints;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd X = X_centre;
    const double t = count > 1 ? static_cast<double>(k) / (count - 1) : 0.5;
    X[rotation] = box.lower[rotation] + t * (box.upper[rotation] - box.lower[rotation]);
    joints.push_back(ikm_within_strokes(model, geometry, X));
  }
  return joints;
}

std::vector<Eigen::VectorXd> equal_displacement_set(const MechanismModel& model,
                                                    const ParameterSet& geometry,
                                                    const Eigen::VectorXd& X_centre,
                                                    double span, int count) {
  const Eigen::VectorXd q0 = ikm_within_strokes(model, geometry, X_centre);
  std::vector<Eigen::VectorXd> joints;
  for (int k = 0; k < count; ++k) {
    const double t = count > 1 ? static_cast<double>(k) / (count - 1) - 0.5 : 0.0;
    joints.push_back(q0 + Eigen::VectorXd::Constant(q0.size(), t * span));
    try {
      check_strokes(model, geometry.strokes(), joints.back());
    } catch (const WorkspaceError& e) {
      throw WorkspaceError(fmt::format("equal-displacement set ({} apart, pose {} of {}): {}", span,
                                       k + 1, count, e.what()));
    }
  }
  return joints;
}

std::string locked_set_name(int actuator) { return fmt::format("locked_{}", actuator); }

namespace {

/// The pose of locked set `actuator` at phase t on a circle of `radius` about X_centre,
/// with q[actuator] = q_lock exactly, or nullopt when it cannot be held there.
std::optional<Eigen::VectorXd> locked_pose(const MechanismModel& model, const Eigen::VectorXd& xi,
                                           const Eigen::VectorXd& X_centre, int actuator,
                                           double q_lock, double radius, double t,
                                           Eigen::VectorXd* X_out) {
  Eigen::VectorXd X = X_centre;
  X[1] += radius * std::cos(t);
  X[2] += radius * std::sin(t);
  if (X.size() > 3) X[3] += 0.03 * std::sin(2 * t);
  Eigen::VectorXd q = model.ikm(xi, X);
  for (int it = 0; it < 20 && std::abs(q[actuator] - q_lock) > 1e-13; ++it) {
    const Eigen::MatrixXd J = model.jacobian(xi, X);
    if (!(std::abs(J(actuator, 0)) > 1e-12)) return std::nullopt;  // X[0] does not move it
    X[0] -= (q[actuator] - q_lock) / J(actuator, 0);
    q = model.ikm(xi, X);
  }
  if (!(std::abs(q[actuator] - q_lock) < 1e-9)) return std::nullopt;
  q[actuator] = q_lock;  // exactly: the samples are grouped by this value
  *X_out = X;
  return q;
}

}  // namespace

std::vector<Eigen::VectorXd> locked_actuator_set(const MechanismModel& model,
                                                 const ParameterSet& geometry,
                                                 const Eigen::VectorXd& X_centre, int actuator,
                                                 double q_lock_offset, int count,
                                                 const LockedPoseFilter& accept) {
  const Eigen::VectorXd& xi = geometry.values();
  PMCAL_THROW_UNLESS(actuator >= 0 && actuator < model.num_actuators(), InputError,
                     "locked_actuator_set: actuator {} of mechanism '{}', which has {}",
                     actuator + 1, model.name(), model.num_actuators());
  PMCAL_THROW_UNLESS(model.pose_dim() >= 3 && X_centre.size() == model.pose_dim(), InputError,
                     "locked_actuator_set: mechanism '{}' has {} pose coordinates (at least 3 "
                     "needed: X, Y, Z) and the centre pose {}",
                     model.name(), model.pose_dim(), X_centre.size());
  const double q_lock = model.ikm(xi, X_centre)[actuator] + q_lock_offset;
  std::vector<Eigen::VectorXd> joints;
  Eigen::VectorXd X;
  if (!accept) {
    for (int k = 0; k < count; ++k) {
      const double t = 2 * M_PI * k / std::max(count, 1);
      const auto q = locked_pose(model, xi, X_centre, actuator, q_lock, 0.12, t, &X);
      PMCAL_THROW_UNLESS(q.has_value(), NumericalError,
                         "locked_actuator_set: pose {} cannot hold actuator {} at q = {:.6f} m",
                         k, actuator + 1, q_lock);
      check_strokes(model, geometry.strokes(), *q, &X);
      joints.push_back(*q);
    }
    return joints;
  }
  // Candidates kept by `accept`, then `count` of them spread out in (Y, Z).
  constexpr int kPhases = 24;
  std::vector<Eigen::VectorXd> kept_q;
  std::vector<Eigen::Vector2d> kept_YZ;
  int candidates = 0;
  for (const double radius : {0.18, 0.15, 0.12, 0.09, 0.06})
    for (int k = 0; k < kPhases; ++k) {
      ++candidates;
      const auto q = locked_pose(model, xi, X_centre, actuator, q_lock, radius,
                                 2 * M_PI * k / kPhases, &X);
      if (!q) continue;
      try {
        check_strokes(model, geometry.strokes(), *q, &X);
      } catch (const WorkspaceError&) {
        continue;
      }
      if (!accept(*q)) continue;
      kept_q.push_back(*q);
      kept_YZ.emplace_back(X[1], X[2]);
    }
  PMCAL_THROW_UNLESS(static_cast<int>(kept_q.size()) >= count, InputError,
                     "locked set of actuator {} at q = {:.6f} m: {} of {} candidate poses within "
                     "the strokes are accepted (the locked leg's rods measurable), {} needed",
                     actuator + 1, q_lock, kept_q.size(), candidates, count);
  std::vector<char> taken(kept_q.size(), 0);
  std::vector<double> nearest(kept_q.size(), std::numeric_limits<double>::infinity());
  std::size_t next = 0;
  for (int n = 0; n < count; ++n) {
    taken[next] = 1;
    joints.push_back(kept_q[next]);
    double farthest = -1;
    for (std::size_t j = 0; j < kept_q.size(); ++j) {
      nearest[j] = std::min(nearest[j], (kept_YZ[j] - kept_YZ[next]).norm());
      if (!taken[j] && nearest[j] > farthest) farthest = nearest[j];
    }
    for (std::size_t j = 0; j < kept_q.size(); ++j)
      if (!taken[j] && nearest[j] == farthest) {
        next = j;
        break;
      }
  }
  return joints;
}

}  // namespace pmcal
