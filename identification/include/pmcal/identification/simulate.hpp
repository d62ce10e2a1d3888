// Direct simulation of observations: what an ideal camera at X_CB would measure
// of a robot of geometry xi, then Gaussian measurement noise. The fast path of
// Monte Carlo experiments and the test bed of the identifiers.
#pragma once

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"

namespace pmcal {

struct NoiseLevels {
  double board_position = 0.0;  ///< m, per axis
  double board_angle = 0.0;     ///< rad, per axis
  double leg_direction = 0.0;   ///< rad, per axis orthogonal to the rod
  double leg_moment = 0.0;      ///< m: line position at its point nearest the camera, per axis
};

/// Noise-free observations at encoder values q: the board pose and every rod line.
/// `sigma` fields are set from `noise` (a floor keeps weights finite at zero noise).
Sample observe(const MechanismModel& model, const Eigen::VectorXd& xi, const Setup& setup,
               const Eigen::VectorXd& q, const std::string& set, const NoiseLevels& noise = {});

/// What the model of geometry xi with setup `setup` predicts for each recorded
/// sample: the same encoder values, set, rods and standard deviations, noise-free.
/// Identifiability is analysed on these, where model and data agree exactly.
std::vector<Sample> predicted_samples(const MechanismModel& model, const Eigen::VectorXd& xi,
                                      const Setup& setup, const std::vector<const Sample*>& recorded);

/// Adds Gaussian noise of the given levels to a sample's board pose and rod lines.
void add_noise(Sample& sample, const NoiseLevels& noise, std::mt19937_64& rng);

/// Pose sets for the Jacobian method's base axes: `count` pure end-effector rotations
/// about X_centre (varying pose coordinate `rotation`) and `count` equal displacements
/// of every actuator from IKM(X_centre), spanning `span` (joint units). Throws
/// WorkspaceError if a joint value leaves the geometry's strokes.
std::vector<Eigen::VectorXd> rotation_set(const MechanismModel& model, const ParameterSet& geometry,
                                          const Eigen::VectorXd& X_centre, int rotation,
                                          int count);
std::vector<Eigen::VectorXd> equal_displacement_set(const MechanismModel& model,
                                                    const ParameterSet& geometry,
                                                    const Eigen::VectorXd& X_centre,
                                                    double span, int count);

/// Pose-set labels of the locked-actuator sets: actuator i (1-based) locked, the
/// others moving (pose_set_kinds::kLockedActuators, method.hpp).
std::string locked_set_name(int actuator);

/// Whether a candidate joint vector of a locked set is kept (e.g. the locked leg's rods
/// measurable in the image: the experiment's visibility prediction).
using LockedPoseFilter = std::function<bool(const Eigen::VectorXd& q)>;

/// Joint vectors of one locked-actuator set (the I4's four-step legs method, step 1):
/// `count` poses around X_centre with actuator `actuator` (0-based) held at
/// IKM(X_centre)[actuator] + q_lock_offset, reached by correcting X (the pose's first
/// coordinate) by Newton on IKM_actuator(X) = q_lock (for the I4, dq_i/dX = 1, so one
/// step is exact). For mechanisms whose pose starts with X, Y, Z and whose first
/// coordinate moves the held actuator (InputError on fewer than 3 coordinates).
/// Without `accept`: Y and Z on a circle of 0.12 m at `count` equal steps, T varied
/// too; WorkspaceError if a pose is not reachable within the geometry's strokes.
/// With `accept`: candidates on circles of 0.18 to 0.06 m (24 phases each),
/// those within the strokes that `accept` keeps, and of them `count` spread out in
/// (Y, Z) (farthest point first, from the first kept); InputError, naming the
/// actuator and the lock, if fewer than `count` are kept.
std::vector<Eigen::VectorXd> locked_actuator_set(const MechanismModel& model,
                                                 const ParameterSet& geometry,
                                                 const Eigen::VectorXd& X_centre, int actuator,
                                                 double q_lock_offset, int count,
                                                 const LockedPoseFilter& accept = {});

}  // namespace pmcal
