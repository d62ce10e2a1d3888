// What the board's spec and detection files share (not installed).
#pragma once

#include <opencv2/aruco/charuco.hpp>

#include "pmcal/vision/board.hpp"

namespace pmcal::detail {

/// OpenCV's ChArUco board of a charuco spec; InputError for an unknown dictionary.
cv::Ptr<cv::aruco::CharucoBoard> charuco_board(const BoardSpec& spec);

}  // namespace pmcal::detail
