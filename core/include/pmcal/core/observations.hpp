// What a calibration consumes: encoder values and, per image, the board pose and
// the rods' axis lines, all measured in the camera frame C.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pmcal {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Pose of the calibration board (target frame T) in the camera frame, with the
/// standard deviations of its twist: X_CT <- (p + dp, exp([dw]x) R), twist (dp, dw).
struct BoardObservation {
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 1> sigma = Eigen::Matrix<double, 6, 1>::Constant(1e-3);
  /// Full covariance of (dp, dw) when the observer gave one; its diagonal is sigma^2.
  std::optional<Matrix6d> covariance;
};

/// Axis line of one rod (index into MechanismModel::legs()), in the camera frame:
/// unit direction u (from the base-side joint A to the platform-side joint B) and,
/// when the rod radius made it measurable, the moment m = p x u of any point p on it.
struct RodObservation {
  int rod = 0;
  Eigen::Vector3d u_C = Eigen::Vector3d::UnitX();
  std::optional<Eigen::Vector3d> m_C;
  double sigma_u = 1e-3;  ///< rad, per direction component orthogonal to u
  double sigma_m = 1e-3;  ///< m: position of the line at its point nearest the camera centre, per axis
  /// Full covariance of (u_C, m_C) when the observer gave one (rank 4, or 2 without m_C);
  /// sigma_u and sigma_m are then its largest standard deviations across the line.
  std::optional<Matrix6d> covariance;
};

/// The covariance of (dp, dw): `covariance`, or diag(sigma^2).
Matrix6d board_covariance(const BoardObservation& board);
/// The covariance of (u_C, p_C), p_C = u_C x m_C the axis point nearest C: from
/// `covariance`, or sigma_u^2 and sigma_m^2 on each axis across the line.
Matrix6d rod_direction_point_covariance(const RodObservation& rod);

/// Where the camera and the board are: X_CB (base frame in the camera frame) and
/// X_ET (board frame in the end-effector frame).
struct Setup {
  Eigen::Isometry3d X_CB = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_ET = Eigen::Isometry3d::Identity();
};

/// Everything recorded at one configuration of the robot (one image).
struct Sample {
  std::string image;  ///< identifier of the image (file name or index)
  std::string set;    ///< pose set: base_rotation, base_translation, identification, validation, line, ...
  Eigen::VectorXd q;  ///< encoder values
  std::optional<BoardObservation> board;
  std::vector<RodObservation> rods;
};

/// Pose-set labels that pmcal's methods read.
namespace sets {
inline constexpr std::string_view kBaseRotation = "base_rotation";        ///< pure end-effector rotations
inline constexpr std::string_view kBaseTranslation = "base_translation";  ///< equal actuator displacements
inline constexpr std::string_view kIdentification = "identification";
inline constexpr std::string_view kValidation = "validation";
inline constexpr std::string_view kLine = "line";  ///< poses recorded along a straight line
}  // namespace sets

/// The samples of one pose set, in recording order.
std::vector<const Sample*> select(const std::vector<Sample>& samples, std::string_view set);

}  // namespace pmcal
