// The realism presets' background clutter and their lens and sensor effects
// (renderer_internal.hpp, docs/rendering.md).
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "pmcal/core/error.hpp"
#include "renderer_internal.hpp"

namespace pmcal::render_detail {

namespace {

struct Random {
  std::mt19937_64 rng;
  explicit Random(std::uint64_t seed) : rng(seed) {}
  double uniform(double lo = 0.0, double hi = 1.0) {
    return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  }
};

cv::Point2f point(const Eigen::Vector2d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y())};
}

}  // namespace

cv::Mat clutter_background(const CameraModel& camera, const Look& look,
                           const std::vector<Eigen::Vector2d>& rod_dirs) {
  // Drawn at twice the resolution with anti-aliasing, then averaged down.
  constexpr int kUp = 2;
  const int w = camera.width * kUp, h = camera.height * kUp;
  Random r(look.seed ^ 0x6a09e667f3bcc909ULL);
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(std::clamp(look.background, 0.0, 255.0)));
  const auto grey = [&] {
    return cv::Scalar(std::clamp(look.background + r.uniform(-1, 1) * look.clutter_contrast, 0.0, 255.0));
  };
  const double diag = std::hypot(w, h);
  // Boxes: filled rotated rectangles (shelves, crates, cabinets), some outlined.
  for (int k = 0; k < look.clutter_boxes; ++k) {
    const cv::RotatedRect box(cv::Point2f(r.uniform(0, w), r.uniform(0, h)),
                              cv::Size2f(r.uniform(0.03, 0.3) * w, r.uniform(0.03, 0.3) * h),
                              static_cast<float>(r.uniform(-20, 20) + (r.uniform() < 0.5 ? 0 : 90)));
    cv::Point2f c[4];
    box.points(c);
    std::vector<cv::Point> poly(c, c + 4);
    cv::fillConvexPoly(img, poly, grey(), cv::LINE_AA);
    if (r.uniform() < 0.4) cv::polylines(img, poly, true, grey(), kUp * 2, cv::LINE_AA);
  }
  // Stripes: groups of parallel bars (racks, grilles, cable ducts).
  for (int k = 0; k < look.clutter_stripes; ++k) {
    const double angle = r.uniform(0, M_PI), pitch = r.uniform(8, 30) * kUp;
    const Eigen::Vector2d dir(std::cos(angle), std::sin(angle)), across(-dir.y(), dir.x());
    const Eigen::Vector2d centre(r.uniform(0, w), r.uniform(0, h));
    const int bars = 3 + static_cast<int>(r.uniform(0, 8));
    const double len = r.uniform(0.1, 0.5) * diag;
    const cv::Scalar g = grey();
    for (int b = 0; b < bars; ++b) {
      const Eigen::Vector2d c = centre + (b * pitch) * across;
      cv::line(img, point(c - 0.5 * len * dir), point(c + 0.5 * len * dir), g,
               std::max(1, static_cast<int>(pitch * 0.4)), cv::LINE_AA);
    }
  }
  // Random edges and thin lines (cables, seams), some parallel to the rods.
  const int lines = look.clutter_lines + look.clutter_rod_lines;
  for (int k = 0; k < lines; ++k) {
    Eigen::Vector2d dir;
    if (k >= look.clutter_lines && !rod_dirs.empty()) {
      dir = rod_dirs[static_cast<std::size_t>(r.uniform(0, rod_dirs.size())) % rod_dirs.size()];
    } else {
      const double angle = r.uniform(0, M_PI);
      dir = {std::cos(angle), std::sin(angle)};
    }
    const Eigen::Vector2d c(r.uniform(0, w), r.uniform(0, h));
    const double len = r.uniform(0.05, 0.6) * diag;
    cv::line(img, point(c - 0.5 * len * dir), point(c + 0.5 * len * dir), grey(),
             static_cast<int>(r.uniform(1, 7)) * kUp, cv::LINE_AA);
  }
  cv::Mat out;
  img.convertTo(img, CV_32FC1);
  cv::resize(img, out, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
  // Fine texture (concrete, dust), a little below the sensor noise.
  cv::Mat grain(out.size(), CV_32FC1);
  cv::RNG(look.seed ^ 0xbb67ae8584caa73bULL).fill(grain, cv::RNG::NORMAL, 0.0, 0.15 * look.clutter_contrast / 10.0);
  cv::GaussianBlur(grain, grain, cv::Size(0, 0), 1.5);
  return out + grain;
}

namespace {

/// Defocus: the image blurred per depth band, sigma = defocus_px |1 - z_f / z| (thin lens:
/// the blur circle grows with |1/z - 1/z_f|), combined with the base blur; per pixel, the
/// two nearest bands are interpolated.
cv::Mat defocus(const cv::Mat& image, const cv::Mat& depth, const Look& look, double base_px) {
  cv::Mat sigma(depth.size(), CV_32FC1);
  double top = 0.0;
  for (int y = 0; y < depth.rows; ++y) {
    const float* z = depth.ptr<float>(y);
    float* s = sigma.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const double d = look.defocus_px * std::abs(1.0 - look.focus_depth / std::max(z[x], 0.05f));
      s[x] = static_cast<float>(std::sqrt(base_px * base_px + d * d));
      top = std::max(top, static_cast<double>(s[x]));
    }
  }
  constexpr double kBand = 0.25;  // px between bands
  const int bands = std::max(1, static_cast<int>(std::ceil(top / kBand)) + 1);
  std::vector<cv::Mat> blurred(bands);
  for (int b = 0; b < bands; ++b) {
    const double s = b * kBand;
    if (s < 0.05)
      blurred[b] = image;
    else
      cv::GaussianBlur(image, blurred[b], cv::Size(0, 0), s, s, cv::BORDER_REPLICATE);
  }
  cv::Mat out(image.size(), CV_32FC1);
  for (int y = 0; y < image.rows; ++y) {
    const float* s = sigma.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < image.cols; ++x) {
      const double f = s[x] / kBand;
      const int b0 = std::min(bands - 1, static_cast<int>(f));
      const int b1 = std::min(bands - 1, b0 + 1);
      const double w = std::clamp(f - b0, 0.0, 1.0);
      o[x] = static_cast<float>((1 - w) * blurred[b0].at<float>(y, x) +
                                w * blurred[b1].at<float>(y, x));
    }
  }
  return out;
}

/// A short straight motion-blur kernel of length `len` px at `angle`, sub-pixel splatted.
cv::Mat motion_kernel(double len, double angle) {
  const int half = static_cast<int>(std::ceil(len / 2.0)) + 1;
  cv::Mat k = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32FC1);
  constexpr int kSteps = 33;
  for (int s = 0; s < kSteps; ++s) {
    const double t = len * (s / (kSteps - 1.0) - 0.5);
    const double x = half + t * std::cos(angle), y = half + t * std::sin(angle);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    k.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    k.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    k.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    k.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  return k / cv::sum(k)[0];
}

}  // namespace

cv::Mat optics_and_sensor(const cv::Mat& radiance, const cv::Mat& depth, const Look& look,
                          double base_blur_px, double extra_noise_sd) {
  cv::Mat img = defocus(radiance, depth, look, base_blur_px);
  if (look.motion_px > 0.05)
    cv::filter2D(img, img, -1, motion_kernel(look.motion_px, look.motion_angle), cv::Point(-1, -1),
                 0.0, cv::BORDER_REPLICATE);
  // Vignetting (radial falloff) and uneven light (a gradient across the view).
  const double cx = 0.5 * (img.cols - 1), cy = 0.5 * (img.rows - 1), r2 = cx * cx + cy * cy;
  const double gx = std::cos(look.gradient_angle), gy = std::sin(look.gradient_angle);
  // Shot noise (variance proportional to the signal) and read noise, from the seed.
  cv::Mat normal(img.size(), CV_32FC1);
  cv::RNG(look.seed ^ 0x3c6ef372fe94f82bULL).fill(normal, cv::RNG::NORMAL, 0.0, 1.0);
  const double read2 = look.read_noise * look.read_noise + extra_noise_sd * extra_noise_sd;
  for (int y = 0; y < img.rows; ++y) {
    float* p = img.ptr<float>(y);
    const float* n = normal.ptr<float>(y);
    for (int x = 0; x < img.cols; ++x) {
      const double dx = x - cx, dy = y - cy;
      const double gain = (1.0 - look.vignetting * (dx * dx + dy * dy) / r2) *
                          (1.0 + look.gradient * (dx * gx + dy * gy) / std::sqrt(r2));
      double s = std::max(0.0, p[x] * gain);
      s += n[x] * std::sqrt(read2 + look.shot_gain * s);
      s = 255.0 * std::pow(std::clamp(s, 0.0, 255.0) / 255.0, 1.0 / look.gamma);
      p[x] = static_cast<float>(s);
    }
  }
  cv::Mat out;
  img.convertTo(out, CV_8UC1);
  if (look.jpeg_quality > 0) {
    std::vector<std::uint8_t> bytes;
    PMCAL_THROW_UNLESS(cv::imencode(".jpg", out, bytes, {cv::IMWRITE_JPEG_QUALITY, look.jpeg_quality}),
                       NumericalError, "render: JPEG encoding at quality {} failed", look.jpeg_quality);
    cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
    PMCAL_THROW_UNLESS(!decoded.empty() && decoded.size() == out.size(), NumericalError,
                       "render: JPEG decoding failed");
    out = decoded;
  }
  return out;
}

}  // namespace pmcal::render_detail
