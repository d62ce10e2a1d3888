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

void draw_labels(cv::Mat& overlay, const std::vector<RodLabel>& labels) {
  for (const RodLabel& l : labels) {
    const cv::Scalar colour = l.measured ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 255);
    if (!l.measured)
      cv::line(overlay, cv::Point2d(l.from.x(), l.from.y()), cv::Point2d(l.to.x(), l.to.y()),
               colour, 1, cv::LINE_AA);
    const Eigen::Vector2d m = 0.5 * (l.from + l.to);
    cv::putText(overlay, l.text.substr(0, 48), cv::Point2d(m.x() + 4, m.y()),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv::LINE_AA);
  }
}

}  // namespace pmcal::legs
