// Lighting and sensor effects drawn over a rendered image, to reproduce what a workshop
// does to a board: a soft shadow edge across it, a saturated glare blob, vignetting, JPEG.
// Header-only; used by the board tests and bench/bench_vision_accuracy.
#pragma once

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace pmcal::testing {

struct ImageEffects {
  double shadow_depth = 0.0;     ///< fraction of the light the shadow removes
  double shadow_width_px = 6.0;  ///< width of its soft edge (Gaussian sd)
  cv::Point2d shadow_point;      ///< a point of the shadow's edge
  double shadow_angle = 0.0;     ///< direction of the edge (rad); the shadow on its left
  double glare_peak = 0.0;       ///< grey levels added at the glare's centre
  double glare_radius_px = 30.0; ///< Gaussian sd of the glare blob
  cv::Point2d glare_centre;
  double vignetting = 0.0;       ///< fraction of the light lost in the frame's corners
  int jpeg_quality = 0;          ///< 0: no compression
};

/// The effects applied in the order light reaches the sensor: shadow and glare on the
/// scene, vignetting by the lens, then rounding to 8 bits (saturating) and JPEG.
inline cv::Mat apply_effects(const cv::Mat& grey, const ImageEffects& e) {
  cv::Mat f;
  grey.convertTo(f, CV_32F);
  const double cx = 0.5 * (grey.cols - 1), cy = 0.5 * (grey.rows - 1);
  const double r2_max = cx * cx + cy * cy;
  const double nx = -std::sin(e.shadow_angle), ny = std::cos(e.shadow_angle);  // into the light
  for (int v = 0; v < f.rows; ++v) {
    float* row = f.ptr<float>(v);
    for (int u = 0; u < f.cols; ++u) {
      double g = row[u];
      if (e.shadow_depth > 0) {
        const double s = ((u - e.shadow_point.x) * nx + (v - e.shadow_point.y) * ny) /
                         std::max(1e-6, e.shadow_width_px);
        const double lit = 0.5 * std::erfc(-s / std::sqrt(2.0));  // 0 in the shadow, 1 in light
        g *= 1.0 - e.shadow_depth * (1.0 - lit);
      }
      if (e.glare_peak > 0) {
        const double du = u - e.glare_centre.x, dv = v - e.glare_centre.y;
        g += e.glare_peak * std::exp(-(du * du + dv * dv) / (2 * e.glare_radius_px * e.glare_radius_px));
      }
      if (e.vignetting > 0) g *= 1.0 - e.vignetting * ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / r2_max;
      row[u] = static_cast<float>(g);
    }
  }
  cv::Mat out;
  f.convertTo(out, CV_8U);  // rounds and saturates
  if (e.jpeg_quality > 0) {
    std::vector<unsigned char> bytes;
    cv::imencode(".jpg", out, bytes, {cv::IMWRITE_JPEG_QUALITY, e.jpeg_quality});
    out = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  }
  return out;
}

/// Random effects of a "workshop" (strong) or "lab" (mild) kind over a region of interest
/// (the board's image box, say): the shadow edge and the glare fall inside it.
inline ImageEffects random_effects(bool workshop, const cv::Rect& roi, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  ImageEffects e;
  const auto inside = [&] {
    return cv::Point2d(roi.x + roi.width * (0.2 + 0.6 * uni(rng)),
                       roi.y + roi.height * (0.2 + 0.6 * uni(rng)));
  };
  e.shadow_depth = workshop ? 0.4 + 0.3 * uni(rng) : 0.2 + 0.2 * uni(rng);
  e.shadow_width_px = 2.0 + 6.0 * uni(rng);
  e.shadow_point = inside();
  e.shadow_angle = 2 * M_PI * uni(rng);
  e.glare_peak = workshop ? 200.0 + 150.0 * uni(rng) : 60.0 + 60.0 * uni(rng);
  e.glare_radius_px = 0.06 * std::max(roi.width, roi.height) * (0.7 + 0.6 * uni(rng));
  e.glare_centre = inside();
  e.vignetting = workshop ? 0.35 : 0.2;
  e.jpeg_quality = workshop ? 75 : 90;
  return e;
}

}  // namespace pmcal::testing
