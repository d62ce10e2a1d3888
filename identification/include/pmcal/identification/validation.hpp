// Validation of a parameter set, after Renaud et al. 2004, section IV.D: gaps
// between board-measured and DKM-predicted end-effector displacements (Table II),
// straightness of DKM poses recorded along a line (Table III), and the error of
// DKM-predicted positions on held-out poses. Generic over MechanismModel.
//
// Frames: B base, C camera, E end-effector, T calibration board. p_ET is the board
// origin in E (p_EoTo_E); the DKM puts it at p_BT = end_effector(xi, DKM(xi, q)) * p_ET.
// Each function throws InputError naming the set if it has fewer than 2 usable
// samples, and WorkspaceError or NumericalError naming the image if the DKM fails.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"

namespace pmcal {

/// Statistics of signed values (or of distances), in metres.
struct GapStatistics {
  int count = 0;
  double mean = 0.0;
  double rms = 0.0;
  double max_abs = 0.0;
};
GapStatistics gap_statistics(const std::vector<double>& values);

/// One pair of consecutive board-carrying samples of a set.
struct DisplacementGap {
  std::string from, to;    ///< images
  double measured = 0.0;   ///< |p_CT(to) - p_CT(from)|, from the board poses
  double predicted = 0.0;  ///< |p_BT(to) - p_BT(from)|, from the DKM (distances are frame-invariant)
  double gap = 0.0;        ///< measured - predicted
};
struct DisplacementGaps {
  std::vector<DisplacementGap> pairs;
  GapStatistics stats;  ///< of the gaps: Table II's mean and RMS
};

/// Table II: the samples of `set` that have a board pose, taken in order, and the gap
/// between measured and predicted displacement of the board origin for each consecutive pair.
DisplacementGaps displacement_gaps(const MechanismModel& model, const Eigen::VectorXd& xi,
                                   const std::vector<Sample>& samples, std::string_view set,
                                   const Eigen::Vector3d& p_ET = Eigen::Vector3d::Zero());

/// A least-squares 3D line (the principal axis) and the distances of the points to it.
struct Straightness {
  int count = 0;
  double rms = 0.0;  ///< RMS distance to the line, m
  double max = 0.0;  ///< largest distance, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      ///< centroid, on the line
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< unit
};

/// Fits the line through `points`; InputError naming `what` if there are fewer than 2
/// or they do not move (spread below 1 nm), since then there is no line.
Straightness fit_line(const std::vector<Eigen::Vector3d>& points, std::string_view what);

/// Table III: straightness of the DKM positions p_BT (p_ET = 0: of E itself) of the
/// samples of `set`.
Straightness straightness(const MechanismModel& model, const Eigen::VectorXd& xi,
                          const std::vector<Sample>& samples,
                          std::string_view set = sets::kLine,
                          const Eigen::Vector3d& p_ET = Eigen::Vector3d::Zero());

struct PredictionError {
  std::string image;
  Eigen::Vector3d measured_p_BT, predicted_p_BT;
  double error = 0.0;  ///< |measured - predicted|, m
};
struct PredictionErrors {
  std::vector<PredictionError> samples;
  GapStatistics stats;  ///< of the distances (mean, RMS, max)
};

/// Held-out poses: for every sample of `set` with a board pose, the board origin measured
/// in the base frame, X_BC * p_CT, against the DKM's p_BT. X_BC comes from the caller
/// (for instance identified with the geometry).
PredictionErrors prediction_errors(const MechanismModel& model, const Eigen::VectorXd& xi,
                                   const std::vector<Sample>& samples, const Eigen::Isometry3d& X_BC,
                                   std::string_view set = sets::kValidation,
                                   const Eigen::Vector3d& p_ET = Eigen::Vector3d::Zero());

}  // namespace pmcal
