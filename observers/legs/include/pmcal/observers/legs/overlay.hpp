// The overlay: what the legs observer found, drawn on a colour copy of the image.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace pmcal::legs {

/// One measured rod as drawn: its edge points and its measured axis between the points
/// nearest its predicted ends (pixels).
struct RodOverlay {
  std::vector<Eigen::Vector2d> edge_pixels;
  std::optional<Eigen::Vector2d> axis_from, axis_to;
};

/// Edge points as yellow dots, axes as cyan lines, on `overlay` (CV_8UC3).
void draw_rods(cv::Mat& overlay, const std::vector<RodOverlay>& rods);

}  // namespace pmcal::legs
