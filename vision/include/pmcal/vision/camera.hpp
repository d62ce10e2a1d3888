// The camera: OpenCV's pinhole model with its distortion coefficients, and its
// intrinsics file (OpenCV FileStorage YAML, as cv::calibrateCamera users have it).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace pmcal {

/// Intrinsics. A point p_C (camera frame C: x right, y down, z along the optical
/// axis) is seen at pixel K * distort(x / z, y / z); pixel centres are at integers.
struct CameraModel {
  int width = 0;
  int height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  /// OpenCV's order: k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tau_x tau_y]]]]; empty = none.
  Eigen::VectorXd distortion;

  /// Pixel of a point in front of the camera (z > 0); nullopt behind it.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_C) const;
  /// Normalised image point (x / z, y / z, undistorted) of a pixel; inverse of project().
  Eigen::Vector2d normalised(const Eigen::Vector2d& pixel) const;
  /// Distorted pixel of a normalised image point.
  Eigen::Vector2d pixel(const Eigen::Vector2d& normalised) const;
};

/// Uncertainty and quality figures of a calibration, written beside the intrinsics.
struct CameraCalibrationStats {
  double rms_px = 0.0;                  ///< RMS reprojection error over all corners
  std::vector<double> per_view_rms_px;  ///< per image, in the order of `views`
  std::vector<std::string> views;       ///< image names used
  Eigen::VectorXd
      intrinsics_sd;  ///< OpenCV's stdDeviationsIntrinsics order: fx fy cx cy k1 k2 p1 p2 k3 ...
  std::string board;  ///< board spec used (optional)
  /// Board corner positions p_T identified with the camera (--release-object), else empty.
  std::vector<Eigen::Vector3d> board_points_T;
  std::vector<Eigen::Vector3d> board_points_sd;  ///< their standard deviations, m
};

/// The camera of the paper: 1024 x 768 pixels, 3.6 mm lens, 4.65 um square pixels
/// (a 1/3" sensor), principal point at the centre, no distortion.
CameraModel paper_camera();

/// Reads camera_matrix, distortion_coefficients, image_width, image_height.
/// InputError naming the file and the field when one is missing or malformed.
CameraModel read_camera(const std::filesystem::path& file);
/// Writes the same fields (and the statistics when given), atomically.
void write_camera(const std::filesystem::path& file, const CameraModel& camera,
                  const CameraCalibrationStats* stats = nullptr);

}  // namespace pmcal
