// The overlay: what the legs observer found, drawn on a colour copy of the image.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace pmcal::legs {

/// One measured rod as drawn: its edge points and its measured axis between the points
/// nearest its predicted ends (pixels).
struct RodOverlay {
  std::vector<Eigen::Vector2d> edge_pixels;
  std::optional<Eigen::Vector2d> axis_from, axis_to;
};

/// A rod's label at its predicted image midpoint: its evidence when measured (green), its
/// reason when refused (red, with its predicted axis from `from` to `to`).
struct RodLabel {
  Eigen::Vector2d from, to;
  std::string text;
  bool measured = false;
};

/// The labels on `overlay` (CV_8UC3).
void draw_labels(cv::Mat& overlay, const std::vector<RodLabel>& labels);

/// Edge points as yellow dots, axes as cyan lines, on `overlay` (CV_8UC3).
void draw_rods(cv::Mat& overlay, const std::vector<RodOverlay>& rods);

}  // namespace pmcal::legs
