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
};

struct CameraCalibration {
  CameraModel camera;
  CameraCalibrationStats stats;
  std::vector<std::string> skipped;  ///< views without a usable board, with why
};

/// Reads an image as 8-bit grey; InputError naming the file if it is missing or undecodable.
cv::Mat read_grey_image(const std::filesystem::path& file);

/// Calibrates from `views` (all of one size). Views without a usable board are
/// skipped and listed; fewer than 3 usable views is an InputError, a failed or
/// non-finite solve a NumericalError.
CameraCalibration calibrate_camera(const BoardSpec& board, const std::vector<CalibrationView>& views,
                                   const CameraCalibrationOptions& options = {});

}  // namespace pmcal
