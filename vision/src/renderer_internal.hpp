// Internal to the renderer (renderer.cpp, renderer_realism.cpp): ray-object geometry in
// the camera frame C, rays through the lens, and per-row footprints of objects.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "pmcal/vision/renderer.hpp"

namespace pmcal::render_detail {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinDepth = 1e-3;  // m: points nearer the camera plane are "behind" it

/// A rod in the camera frame: axis from A along unit u, length L, radius r.
struct Cylinder {
  Eigen::Vector3d A, u;
  double L = 0.0, r = 0.0;
};

/// The board outline in the camera frame: p_C = R p_T + t, printed area [lo, hi] in (x_T, y_T).
struct Plate {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  Eigen::Vector2d lo, hi;
  bool facing = false;  ///< the printed face (toward -z_T) is toward the camera
};

/// Nearest intersection t > 0 of the ray t * d with the closed cylinder (side and caps).
inline double intersect(const Cylinder& c, const Eigen::Vector3d& d, Eigen::Vector3d* normal) {
  const double du = d.dot(c.u), Au = c.A.dot(c.u);
  const Eigen::Vector3d dp = d - du * c.u;    // ray direction across the axis
  const Eigen::Vector3d p0 = c.A - Au * c.u;  // axis point nearest C
  double best = kInf;
  const double a = dp.squaredNorm(), b = dp.dot(p0), cc = p0.squaredNorm() - c.r * c.r;
  const double disc = b * b - a * cc;
  if (a > 0.0 && disc >= 0.0) {
    const double t = (b - std::sqrt(disc)) / a;  // entry point of the infinite cylinder
    const double s = t * du - Au;
    if (t > 0.0 && s >= 0.0 && s <= c.L) {
      best = t;
      if (normal) *normal = (t * d - c.A - s * c.u) / c.r;
    }
  }
  if (std::abs(du) > 1e-15) {
    for (const double s : {0.0, c.L}) {  // end caps, discs of normal -u (at A) and +u (at B)
      const double t = (Au + s) / du;
      if (t <= 0.0 || t >= best) continue;
      if ((t * d - c.A - s * c.u).squaredNorm() > c.r * c.r) continue;
      best = t;
      if (normal) *normal = s == 0.0 ? Eigen::Vector3d(-c.u) : c.u;
    }
  }
  return best;
}

/// Intersection t > 0 of the ray t * d with the board's printed rectangle, and p_T.
inline double intersect(const Plate& p, const Eigen::Vector3d& d, Eigen::Vector2d* p_T) {
  const Eigen::Vector3d n = p.R.col(2);
  const double nd = n.dot(d);
  if (std::abs(nd) < 1e-15) return kInf;
  const double t = n.dot(p.t) / nd;
  if (t <= 0.0) return kInf;
  const Eigen::Vector3d q = p.R.transpose() * (t * d - p.t);
  if (q.x() < p.lo.x() || q.x() > p.hi.x() || q.y() < p.lo.y() || q.y() > p.hi.y()) return kInf;
  if (p_T) *p_T = q.head<2>();
  return t;
}

/// Bilinear lookup of an 8-bit texture at continuous pixel coordinates (centres at integers).
inline double bilinear(const cv::Mat& tex, double x, double y) {
  x = std::clamp(x, 0.0, tex.cols - 1.0);
  y = std::clamp(y, 0.0, tex.rows - 1.0);
  const int x0 = std::min(static_cast<int>(x), tex.cols - 2 < 0 ? 0 : tex.cols - 2);
  const int y0 = std::min(static_cast<int>(y), tex.rows - 2 < 0 ? 0 : tex.rows - 2);
  const int x1 = std::min(x0 + 1, tex.cols - 1), y1 = std::min(y0 + 1, tex.rows - 1);
  const double fx = x - x0, fy = y - y0;
  const auto at = [&](int r, int c) { return static_cast<double>(tex.at<std::uint8_t>(r, c)); };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x1)) +
         fy * ((1 - fx) * at(y1, x0) + fx * at(y1, x1));
}

/// Per image row, the pixel interval [lo, hi] where an object can be seen (empty: lo > hi).
struct Footprint {
  std::vector<int> lo, hi;
  explicit Footprint(int height) : lo(height, std::numeric_limits<int>::max()), hi(height, -1) {}
  void everywhere(int width) {
    std::fill(lo.begin(), lo.end(), 0);
    std::fill(hi.begin(), hi.end(), width - 1);
  }
  /// Covers the box of a projected segment grown by `margin` px.
  void add_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double margin, int width) {
    const int height = static_cast<int>(lo.size());
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - margin)));
    const int y1 =
        std::min(height - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + margin)));
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - margin)));
    const int x1 =
        std::min(width - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + margin)));
    if (x0 > x1) return;
    for (int y = y0; y <= y1; ++y) {
      lo[y] = std::min(lo[y], x0);
      hi[y] = std::max(hi[y], x1);
    }
  }
  /// Covers the projection of the polyline `points` (in C), or everything if one is behind C.
  void add_polyline(const CameraModel& camera, const std::vector<Eigen::Vector3d>& points,
                    double margin) {
    std::vector<Eigen::Vector2d> pixels;
    for (const Eigen::Vector3d& p : points) {
      const std::optional<Eigen::Vector2d> px =
          p.z() > kMinDepth ? camera.project(p) : std::nullopt;
      if (!px || !px->allFinite()) return everywhere(camera.width);
      pixels.push_back(*px);
    }
    for (std::size_t k = 0; k + 1 < pixels.size(); ++k)
      add_segment(pixels[k], pixels[k + 1], margin, camera.width);
    if (pixels.size() == 1) add_segment(pixels[0], pixels[0], margin, camera.width);
  }
};

inline Eigen::Vector3d ray(const CameraModel& camera, double x, double y) {
  const Eigen::Vector2d n = camera.normalised(Eigen::Vector2d(x, y));
  return {n.x(), n.y(), 1.0};
}

/// RodTruth::visible_fraction: of 100 points evenly spread along the axis of `rod`, those
/// inside the image that `hidden(p)` (something on the ray from C to p first) leaves seen.
template <typename Hidden>
double visible_fraction(const CameraModel& camera, const Cylinder& rod, const Hidden& hidden) {
  constexpr int kSamples = 100;
  int visible = 0;
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::Vector3d p = rod.A + (rod.L * (s + 0.5) / kSamples) * rod.u;
    const std::optional<Eigen::Vector2d> px = p.z() > kMinDepth ? camera.project(p) : std::nullopt;
    if (!px || px->x() < -0.5 || px->y() < -0.5 || px->x() > camera.width - 0.5 ||
        px->y() > camera.height - 0.5)
      continue;
    if (!hidden(p)) ++visible;
  }
  return static_cast<double>(visible) / kSamples;
}

}  // namespace pmcal::render_detail

namespace pmcal::render_detail {

/// A body placed in C: box of half extents `half` about S's origin, or a cylinder of
/// radius half.x() and half length half.z() along z_S.
struct Solid {
  Body::Shape shape = Body::Shape::kBox;
  Eigen::Isometry3d X_CS = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  double albedo = 0.0;
};

/// The per-image draw of a realism preset's effects (renderer_realism.cpp).
struct Look {
  Eigen::Vector3d light_C = Eigen::Vector3d::UnitZ();  ///< unit, toward the light
  double light = 1.0, ambient = 0.3;
  double rod_albedo = 180.0, rod_specular = 0.5, rod_shininess = 30.0, rod_limb = 0.3;
  double board_black = 25.0, board_white = 225.0, board_specular = 0.05, board_shininess = 8.0;
  double body_specular = 0.1;
  // Background clutter.
  double background = 70.0, clutter_contrast = 25.0;
  int clutter_boxes = 10, clutter_lines = 10, clutter_stripes = 2, clutter_rod_lines = 0;
  double photo_chance = 0.0;  ///< of a photograph (opencv-doc) under the clutter
  // Optics and sensor.
  double vignetting = 0.1, gradient = 0.1, gradient_angle = 0.0;
  double defocus_px = 0.5, focus_depth = 2.0;  ///< blur sigma at infinite depth, in focus at
  double motion_px = 0.0, motion_angle = 0.0;
  double read_noise = 1.0, shot_gain = 0.02, gamma = 1.0;
  int jpeg_quality = 0;  ///< 0: no JPEG
  std::uint64_t seed = 0;
};

Look draw_look(const RenderOptions& options, const Eigen::Vector3d& up_C, double focus_depth);

/// Bodies in C from their frames: X_CB, X_CE and the rods' end points in C.
std::vector<Solid> place_bodies(const std::vector<Body>& bodies, const Eigen::Isometry3d& X_CB,
                                const Eigen::Isometry3d& X_CE, const std::vector<RodTruth>& rods);

/// The realism presets' image of rods, bodies and board at out.X_CT (renderer_realism.cpp);
/// sets out.image and the rods' visible fractions. `up_C`: the base's up direction in C.
void draw_realistic(const CameraModel& camera, const BoardSpec& board,
                    const std::vector<Cylinder>& cylinders, const std::vector<Solid>& solids,
                    const Eigen::Vector3d& up_C, const RenderOptions& options, Rendering& out);

/// Effects (renderer_effects.cpp). The clutter background at pixel resolution; `rod_dirs`:
/// image directions of the rods (some clutter edges run parallel to them).
cv::Mat clutter_background(const CameraModel& camera, const Look& look,
                           const std::vector<Eigen::Vector2d>& rod_dirs);
/// Depth-dependent defocus, motion blur, vignetting and uneven light, shot and read noise,
/// gamma, 8 bits and JPEG: `radiance` (CV_32FC1) and `depth` (m) to the final image.
cv::Mat optics_and_sensor(const cv::Mat& radiance, const cv::Mat& depth, const Look& look,
                          double base_blur_px, double extra_noise_sd);

}  // namespace pmcal::render_detail
