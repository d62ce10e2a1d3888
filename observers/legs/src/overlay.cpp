#include "pmcal/observers/legs/overlay.hpp"

#include <opencv2/imgproc.hpp>

namespace pmcal::legs {

void draw_rods(cv::Mat& overlay, const std::vector<RodOverlay>& rods) {
  for (const RodOverlay& m : rods) {
    for (const auto& e : m.edge_pixels)
      cv::circle(overlay, cv::Point2d(e.x(), e.y()), 1, cv::Scalar(0, 255, 255), -1);
    if (m.axis_from && m.axis_to)
      cv::line(overlay, cv::Point2d(m.axis_from->x(), m.axis_from->y()),
               cv::Point2d(m.axis_to->x(), m.axis_to->y()), cv::Scalar(255, 255, 0), 1,
               cv::LINE_AA);
  }
}

}  // namespace pmcal::legs
