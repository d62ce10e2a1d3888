// Intrinsic calibration from views of a board (OpenCV's calibrateCamera, or
// calibrateCameraRO when the board's own geometry is identified too): what
// `pmcal camera calibrate` runs (docs/camera.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/vision/image_file.hpp"

namespace pmcal {

/// One image of the board: a name for messages and the statistics, and its grey pixels.
struct CalibrationView {
  std::string name;
  cv::Mat grey;
};

struct CameraCalibrationOptions {
  bool release_object = false;      ///< identify the board's corners with the camera
  bool fix_k3 = false;              ///< keep the radial coefficient k3 at zero
  double detection_budget_s = 10.0;  ///< per image: offline, so generous
  /// Least angle (deg) between the board planes of some two views. Views all alike in
  /// orientation (a plane moved parallel to itself) cannot tell the focal length from the
  /// board's distance (Zhang 2000, sec. 3.3): the solve then returns garbage with small sd.
  double min_orientation_spread_deg = 10.0;
};

struct CameraCalibration {
  CameraModel camera;
  CameraCalibrationStats stats;
  std::vector<std::string> skipped;  ///< views without a usable board, with why
  double orientation_spread_deg = 0.0;  ///< largest angle between two views' board planes
  /// Jackknife sd of fx: the spread of fx over calibrations that each leave out one view
  /// (one of 12 groups beyond 12 views); 0 with --release-object, which skips it.
  double fx_jackknife_sd = 0.0;
  std::vector<std::string> warnings;  ///< e.g. an sd of fx far below its jackknife spread
};

/// Calibrates from `views` (all of one size). Views without a usable board are
/// skipped and listed; fewer than 3 usable views, or views too alike in orientation
/// (min_orientation_spread_deg), is an InputError, a failed or non-finite solve a
/// NumericalError. stats.intrinsics_sd is OpenCV's, rescaled to the residual count
/// (OpenCV 4.6 divides the squared residuals by N - k, N corners and k unknowns, instead
/// of 2N - k: its sd are sqrt((2N - k) / (N - k)), ~1.4x, too large).
CameraCalibration calibrate_camera(const BoardSpec& board, const std::vector<CalibrationView>& views,
                                   const CameraCalibrationOptions& options = {});

}  // namespace pmcal
