// Board detection: the chessboard or ChArUco search in the whole frame (detect_board) and
// near a predicted pose (detect_board_near), with their checks.
#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <ctime>
#include <cmath>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "board_internal.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/vision/board.hpp"

namespace pmcal {

namespace {

using detail::charuco_board;

/// The calling thread's CPU time. Budgets are measured in it, not in wall time, so
/// that what a search finds does not depend on how busy the machine is.
struct ThreadCpuClock {
  using duration = std::chrono::nanoseconds;
  using rep = duration::rep;
  using period = duration::period;
  using time_point = std::chrono::time_point<ThreadCpuClock>;
  static constexpr bool is_steady = true;
  static time_point now() noexcept {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return time_point(std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec));
  }
};
using Clock = ThreadCpuClock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Whether the image is too uniform to show a board (a fraction of a millisecond).
bool is_uniform(const cv::Mat& grey) {
  cv::Scalar mean, sd;
  cv::meanStdDev(grey, mean, sd);
  return sd[0] < 5.0;
}

/// Half-size of the refinement window: a fraction of the squares' spacing, 2 to 12 px.
int window_half(float spacing_px, double fraction) {
  return std::clamp(static_cast<int>(std::lround(fraction * spacing_px)), 2, 12);
}

/// Sub-pixel refinement with a window that stays within one square.
void refine(const cv::Mat& grey, std::vector<cv::Point2f>& corners, float spacing_px,
            double fraction = 0.4) {
  const int half = window_half(spacing_px, fraction);
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 1e-4));
}

/// The image with its local contrast normalised: (I - local mean) / local sd, over a
/// box of 2 * radius + 1 px, mapped to 128 +- 48 grey levels. Shadows and glare change the
/// light slowly across the board; the squares' contrast survives them.
cv::Mat normalise_contrast(const cv::Mat& grey, int radius) {
  cv::Mat f, mean, mean_sq;
  grey.convertTo(f, CV_32F);
  const cv::Size box(2 * radius + 1, 2 * radius + 1);
  cv::boxFilter(f, mean, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  cv::boxFilter(f.mul(f), mean_sq, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  cv::Mat sd;
  cv::sqrt(cv::max(mean_sq - mean.mul(mean), 0.0), sd);
  cv::Mat out;
  cv::Mat(128.0 + 48.0 * (f - mean) / (sd + 4.0)).convertTo(out, CV_8U);
  return out;
}

/// Grey level from which a pixel is saturated, and the largest saturated fraction of a
/// corner's refinement window: a glare blob clips part of the squares and its own gradient
/// pulls cornerSubPix. A corner whose window spans (5th to 95th percentile) fewer grey levels
/// than kMinContrast, or than kMinRelativeContrast of the board's median corner, lies in
/// deep shadow (or glare washing out its dark squares): too noisy or biased to trust.
constexpr int kSaturated = 250;
constexpr double kMaxSaturatedFraction = 0.02;
/// Unless the saturated pixels are the light squares clipped alike: at most 60 % of the
/// window (the dark squares not reached), their centroid within 0.25 half-window of the corner.
constexpr double kMaxClippedFraction = 0.6;
constexpr double kMaxClipOffCentre = 0.25;
constexpr double kMinContrast = 15.0;
constexpr double kMinRelativeContrast = 0.35;

/// Drops from `det` the corners in glare or in deep shadow, counting them.
void screen_corners(const cv::Mat& grey, int half, BoardDetection& det) {
  const std::size_t n = det.ids.size();
  std::vector<double> contrast(n, 0.0);
  std::vector<bool> glare(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const int u = static_cast<int>(std::lround(det.pixels[i].x()));
    const int v = static_cast<int>(std::lround(det.pixels[i].y()));
    const cv::Rect window =
        cv::Rect(u - half, v - half, 2 * half + 1, 2 * half + 1) & cv::Rect(0, 0, grey.cols, grey.rows);
    if (window.area() == 0) continue;
    std::array<int, 256> histogram{};
    for (int y = window.y; y < window.y + window.height; ++y) {
      const unsigned char* row = grey.ptr<unsigned char>(y);
      for (int x = window.x; x < window.x + window.width; ++x) ++histogram[row[x]];
    }
    // Light squares clipped alike (a glossy board, an exposure set for the background) leave
    // the corner where it is, by symmetry: the saturated pixels then centre on it.
    int saturated = 0;
    double du = 0.0, dv = 0.0;
    for (int y = window.y; y < window.y + window.height; ++y) {
      const unsigned char* row = grey.ptr<unsigned char>(y);
      for (int x = window.x; x < window.x + window.width; ++x)
        if (row[x] >= kSaturated) ++saturated, du += x - det.pixels[i].x(), dv += y - det.pixels[i].y();
    }
    const double fraction = static_cast<double>(saturated) / window.area();
    const double off_centre = saturated > 0 ? std::hypot(du, dv) / saturated : 0.0;
    glare[i] = fraction > kMaxSaturatedFraction &&
               (fraction > kMaxClippedFraction || off_centre > kMaxClipOffCentre * half);
    const auto percentile = [&](double q) {
      int seen = 0;
      for (int g = 0; g < 256; ++g)
        if ((seen += histogram[static_cast<std::size_t>(g)]) >= q * window.area()) return g;
      return 255;
    };
    contrast[i] = percentile(0.95) - percentile(0.05);
  }
  std::vector<double> sorted = contrast;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2), sorted.end());
  const double least = n > 0 ? std::max(kMinContrast, kMinRelativeContrast * sorted[n / 2]) : 0.0;
  BoardDetection kept;
  kept.dropped_glare = det.dropped_glare;
  kept.dropped_shadow = det.dropped_shadow;
  for (std::size_t i = 0; i < n; ++i) {
    if (glare[i]) {
      ++kept.dropped_glare;
    } else if (contrast[i] < least) {
      ++kept.dropped_shadow;
    } else {
      kept.ids.push_back(det.ids[i]);
      kept.pixels.push_back(det.pixels[i]);
    }
  }
  det = std::move(kept);
}

/// Local normalisation radius for a frame: about two squares of the smallest boards found.
int normalisation_radius(const cv::Mat& grey) {
  return std::max(8, std::max(grey.cols, grey.rows) / 40);
}

/// chessboard_grid_is_smooth() over the triples of corners all `held`.
bool grid_is_smooth_where(const std::vector<Eigen::Vector2d>& pixels, const std::vector<bool>& held,
                          int cols, int rows) {
  const auto at = [&](int r, int c) -> const Eigen::Vector2d& {
    return pixels[static_cast<size_t>(r * cols + c)];
  };
  const auto has = [&](int r, int c) { return held[static_cast<size_t>(r * cols + c)]; };
  const auto smooth = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         const Eigen::Vector2d& c) {
    const double spacing = 0.5 * ((b - a).norm() + (c - b).norm());
    return (a - 2 * b + c).norm() / 2 <= std::max(2.0, 0.15 * spacing);
  };
  for (int r = 0; r < rows; ++r)
    for (int c = 1; c + 1 < cols; ++c)
      if (has(r, c - 1) && has(r, c) && has(r, c + 1) &&
          !smooth(at(r, c - 1), at(r, c), at(r, c + 1)))
        return false;
  for (int c = 0; c < cols; ++c)
    for (int r = 1; r + 1 < rows; ++r)
      if (has(r - 1, c) && has(r, c) && has(r + 1, c) &&
          !smooth(at(r - 1, c), at(r, c), at(r + 1, c)))
        return false;
  return true;
}

/// Smallest distance between grid neighbours (row-major cols x rows grid).
float min_spacing(const std::vector<cv::Point2f>& g, int cols, int rows) {
  float d = 1e9f;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const cv::Point2f p = g[static_cast<size_t>(r * cols + c)];
      if (c + 1 < cols)
        d = std::min(d, static_cast<float>(cv::norm(g[static_cast<size_t>(r * cols + c + 1)] - p)));
      if (r + 1 < rows)
        d = std::min(d,
                     static_cast<float>(cv::norm(g[static_cast<size_t>((r + 1) * cols + c)] - p)));
    }
  return d;
}

/// Reorders OpenCV's chessboard grid into BoardSpec::corners() order: the board seen from
/// its printed face is right-handed in the image (x right, y down); the 180-degree
/// ambiguity is resolved by the black corner square when cols + rows is odd, else (and
/// for the 90-degree one of square boards) by keeping T's x axis pointing right in the image.
std::vector<cv::Point2f> orient_chessboard(const cv::Mat& grey, std::vector<cv::Point2f> g,
                                           int cols, int rows) {
  auto at = [&](int r, int c) { return g[static_cast<size_t>(r * cols + c)]; };
  const cv::Point2f ex = at(0, cols - 1) - at(0, 0), ey = at(rows - 1, 0) - at(0, 0);
  if (ex.x * ey.y - ex.y * ey.x < 0) {  // mirrored: reverse the row order
    std::vector<cv::Point2f> f(g.size());
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c)
        f[static_cast<size_t>(r * cols + c)] = g[static_cast<size_t>((rows - 1 - r) * cols + c)];
    g = f;
  }
  if (cols == rows) {
    // Of the four 90-degree rotations of the grid, keep the one whose x axis points the
    // most to the right. New (r, c) = old (n - 1 - c, r).
    std::vector<cv::Point2f> best = g;
    double best_cos = -2;
    for (int k = 0; k < 4; ++k) {
      const cv::Point2f dx = at(0, cols - 1) - at(0, 0);
      const double cos = dx.x / std::max(1e-9, cv::norm(dx));
      if (cos > best_cos) best_cos = cos, best = g;
      std::vector<cv::Point2f> f(g.size());
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c)
          f[static_cast<size_t>(r * cols + c)] = g[static_cast<size_t>((rows - 1 - c) * cols + r)];
      g = f;
    }
    return best;
  }
  bool flip;
  if ((cols + rows) % 2 == 1) {
    // Grey level at the centre of the corner square beyond corner (0, 0), which must be
    // black, against the (white) one beyond corner (0, 1): both extrapolated in the image.
    const cv::Point2f p0 = at(0, 0), px = at(0, 1) - p0, py = at(1, 0) - p0;
    auto grey_at = [&](cv::Point2f p) {
      const int u = std::clamp(static_cast<int>(std::lround(p.x)), 0, grey.cols - 1);
      const int v = std::clamp(static_cast<int>(std::lround(p.y)), 0, grey.rows - 1);
      return static_cast<int>(grey.at<unsigned char>(v, u));
    };
    const int black = grey_at(p0 - 0.5f * px - 0.5f * py);
    const int white = grey_at(p0 + 0.5f * px - 0.5f * py);
    flip = black > white;
  } else {
    flip = (at(0, cols - 1) - at(0, 0)).x < 0;
  }
  if (flip) std::reverse(g.begin(), g.end());
  return g;
}

std::optional<BoardDetection> detect_chessboard(const cv::Mat& grey, const BoardSpec& spec,
                                                double budget_s, Clock::time_point t0) {
  const cv::Size pattern(spec.cols, spec.rows);
  // Search a copy at most 512 px wide first: the detector's cost grows with the image
  // size. In a 1024 x 768 frame it finds squares of 10 px and more (of the frame) this
  // way. cv::findChessboardCorners is not used: on some textures it takes seconds to
  // minutes to find nothing (opencv#23558), and cv::checkChessboard, its pre-check,
  // misses clean boards of 10 px squares.
  const double scale = std::min(1.0, 512.0 / std::max(grey.cols, grey.rows));
  cv::Mat small;
  if (scale < 1.0)
    cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  else
    small = grey;
  std::vector<cv::Point2f> g;
  double used = scale;
  const Clock::time_point t_small = Clock::now();
  bool found = cv::findChessboardCornersSB(small, pattern, g, cv::CALIB_CB_NORMALIZE_IMAGE);
  const double predicted_s = seconds_since(t_small) / (scale * scale);
  // Squares may have been too small in the copy: the full image (~6x the copy's time),
  // when that takes under a tenth of the budget (offline: camera calibration), or else
  // when time allows and cv::checkChessboard sees a board (a few ms; it sees none below
  // ~13 px squares, so under the observers' budget squares of 6 to 9 px are lost, unless
  // the board is looked for near a predicted pose: detect_board_near).
  const bool affordable = predicted_s < 0.1 * budget_s;
  if (!found && scale < 0.9 && seconds_since(t0) + predicted_s < 0.5 * budget_s &&
      (affordable || cv::checkChessboard(grey, pattern))) {
    used = 1.0;
    found = cv::findChessboardCornersSB(grey, pattern, g, cv::CALIB_CB_NORMALIZE_IMAGE);
  }
  // A shadow or glare across the board defeats the search's global normalisation: the
  // copy again with its local contrast normalised, then the full image so.
  if (!found && seconds_since(t0) + seconds_since(t_small) < 0.5 * budget_s) {
    used = scale;
    found = cv::findChessboardCornersSB(normalise_contrast(small, normalisation_radius(small)),
                                        pattern, g, 0);
    if (!found && scale < 0.9 && affordable &&
        seconds_since(t0) + predicted_s < 0.5 * budget_s) {
      used = 1.0;
      found = cv::findChessboardCornersSB(normalise_contrast(grey, normalisation_radius(grey)),
                                          pattern, g, 0);
    }
  }
  if (!found || g.size() != static_cast<size_t>(spec.cols * spec.rows)) return std::nullopt;
  if (seconds_since(t0) > budget_s) return std::nullopt;
  for (cv::Point2f& p : g)
    p = (p + cv::Point2f(0.5f, 0.5f)) * static_cast<float>(1.0 / used) - cv::Point2f(0.5f, 0.5f);
  const float spacing = min_spacing(g, spec.cols, spec.rows);
  if (!(spacing > 3.0f)) return std::nullopt;
  refine(grey, g, spacing);
  g = orient_chessboard(grey, std::move(g), spec.cols, spec.rows);
  BoardDetection det;
  for (size_t i = 0; i < g.size(); ++i) {
    if (!std::isfinite(g[i].x) || !std::isfinite(g[i].y)) return std::nullopt;
    det.ids.push_back(static_cast<int>(i));
    det.pixels.emplace_back(g[i].x, g[i].y);
  }
  // The detector can return a grid with a few corners on the wrong squares (seen once on a
  // board turned by 45 degrees: one row 26 px off); refinement does not mend that.
  if (!chessboard_grid_is_smooth(det.pixels, spec.cols, spec.rows)) return std::nullopt;
  screen_corners(grey, window_half(spacing, 0.4), det);
  return det;
}

std::optional<BoardDetection> detect_charuco(const cv::Mat& grey, const BoardSpec& spec,
                                             double budget_s, Clock::time_point t0) {
  const auto board = charuco_board(spec);
  const auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  std::vector<std::vector<cv::Point2f>> markers, rejected;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, board->dictionary, markers, marker_ids, params, rejected);
  // Markers lost to shadow or glare: looked for again with the local contrast normalised.
  if (marker_ids.size() < board->ids.size() && seconds_since(t0) < 0.5 * budget_s) {
    std::vector<std::vector<cv::Point2f>> more, more_rejected;
    std::vector<int> more_ids;
    cv::aruco::detectMarkers(normalise_contrast(grey, normalisation_radius(grey)),
                             board->dictionary, more, more_ids, params, more_rejected);
    for (std::size_t i = 0; i < more_ids.size(); ++i)
      if (std::find(marker_ids.begin(), marker_ids.end(), more_ids[i]) == marker_ids.end() &&
          std::find(board->ids.begin(), board->ids.end(), more_ids[i]) != board->ids.end()) {
        marker_ids.push_back(more_ids[i]);
        markers.push_back(more[i]);
      }
  }
  if (marker_ids.empty() || seconds_since(t0) > budget_s) return std::nullopt;
  cv::aruco::refineDetectedMarkers(grey, board, markers, marker_ids, rejected);
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(markers, marker_ids, grey, board, corners, ids,
                                       cv::noArray(), cv::noArray(), 2);
  if (ids.size() < 4 || seconds_since(t0) > budget_s) return std::nullopt;
  // Refine again with a window scaled to the squares (interpolateCornersCharuco's is fixed).
  std::vector<cv::Point3f> obj;
  for (int id : ids) obj.push_back(board->chessboardCorners[static_cast<size_t>(id)]);
  std::vector<cv::Point2f> obj2;
  for (const cv::Point3f& p : obj) obj2.emplace_back(p.x, p.y);
  const cv::Mat H = cv::findHomography(obj2, corners);
  if (H.empty()) return std::nullopt;
  std::vector<cv::Point2f> step_px;
  std::vector<cv::Point2f> probe;
  for (const cv::Point2f& p : obj2) {
    probe.push_back(p);
    probe.emplace_back(p.x + static_cast<float>(spec.square), p.y);
    probe.emplace_back(p.x, p.y + static_cast<float>(spec.square));
  }
  cv::perspectiveTransform(probe, step_px, H);
  float spacing = 1e9f;
  for (size_t i = 0; i + 2 < step_px.size(); i += 3)
    spacing = std::min({spacing, static_cast<float>(cv::norm(step_px[i + 1] - step_px[i])),
                        static_cast<float>(cv::norm(step_px[i + 2] - step_px[i]))});
  if (!(spacing > 3.0f)) return std::nullopt;
  // The window stays clear of the markers, (square - marker) / 2 from the corner. (In exact
  // renderings OpenCV's interpolated corners are ~0.7 px off; refined, < 0.1 px.)
  refine(grey, corners, spacing, 0.4 * (spec.square - spec.marker) / spec.square);
  BoardDetection det;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (!std::isfinite(corners[i].x) || !std::isfinite(corners[i].y)) continue;
    det.ids.push_back(ids[i]);
    det.pixels.emplace_back(corners[i].x, corners[i].y);
  }
  if (det.ids.size() < 4) return std::nullopt;
  screen_corners(grey, window_half(spacing, 0.4 * (spec.square - spec.marker) / spec.square), det);
  return det;
}

/// Least normalised cross-correlation of the frame with the board's predicted image, and
/// the margin by which the best shift must beat any other half a square or more from it.
constexpr double kMinMatch = 0.5;
constexpr double kMatchMargin = 0.1;

/// The chessboard near its predicted corners `predicted` (pixels, row-major): the frame
/// in `window` matched with the board's image warped by `H` (board image -> frame pixels),
/// each predicted corner moved by the best shift and refined, then checked.
std::optional<BoardDetection> chessboard_near(const cv::Mat& grey, const BoardSpec& spec,
                                              const cv::Mat& board, double pixels_per_metre,
                                              const cv::Mat& H, const cv::Rect& box, int reach,
                                              const std::vector<cv::Point2f>& predicted,
                                              const std::vector<cv::Point2f>& square_centres,
                                              float spacing) {
  // The template: the board's predicted image over the part of its box that leaves room
  // for every shift inside the frame.
  const cv::Rect inner(reach, reach, grey.cols - 2 * reach, grey.rows - 2 * reach);
  const cv::Rect templ_box = box & inner;
  if (templ_box.area() < box.area() / 2 || templ_box.width < 8 || templ_box.height < 8)
    return std::nullopt;
  const cv::Rect search_box(templ_box.x - reach, templ_box.y - reach, templ_box.width + 2 * reach,
                            templ_box.height + 2 * reach);
  const cv::Mat search = grey(search_box);
  cv::Matx33d to_templ(1, 0, -templ_box.x, 0, 1, -templ_box.y, 0, 0, 1);
  cv::Mat templ;
  cv::warpPerspective(board, templ, cv::Mat(to_templ) * H, templ_box.size(), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::mean(search));
  cv::Mat score;
  cv::matchTemplate(search, templ, score, cv::TM_CCOEFF_NORMED);
  double best = 0.0, second = 0.0;
  cv::Point at;
  cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
  cv::Mat elsewhere(score.size(), CV_8U, cv::Scalar(255));
  cv::circle(elsewhere, at, std::max(1, static_cast<int>(0.5f * spacing)), cv::Scalar(0), -1);
  cv::minMaxLoc(score, nullptr, &second, nullptr, nullptr, elsewhere);
  if (!(best >= kMinMatch && best - second >= kMatchMargin)) return std::nullopt;
  const cv::Point2f shift(static_cast<float>(at.x - reach), static_cast<float>(at.y - reach));

  std::vector<cv::Point2f> start;
  for (const cv::Point2f& p : predicted) start.push_back(p + shift);
  std::vector<cv::Point2f> g = start;
  refine(grey, g, spacing);
  // Each corner where a corner of the squares is: near its start, and with the four
  // squares around it as dark or light as the printed board has them.
  const auto grey_at = [&](cv::Point2f p) {
    const int u = std::clamp(static_cast<int>(std::lround(p.x)), 0, grey.cols - 1);
    const int v = std::clamp(static_cast<int>(std::lround(p.y)), 0, grey.rows - 1);
    return static_cast<double>(grey.at<unsigned char>(v, u));
  };
  const Eigen::Vector2d tl = spec.top_left_T();
  const std::vector<Eigen::Vector3d> corners_T = spec.corners();
  const auto printed_dark = [&](std::size_t corner, int k) {
    const int dx = (k & 1) ? 1 : -1, dy = (k & 2) ? 1 : -1;
    const Eigen::Vector3d& p_T = corners_T[corner];
    const double x = (p_T.x() + 0.5 * dx * spec.square - tl.x()) * pixels_per_metre - 0.5;
    const double y = (p_T.y() + 0.5 * dy * spec.square - tl.y()) * pixels_per_metre - 0.5;
    return board.at<unsigned char>(static_cast<int>(std::lround(y)),
                                   static_cast<int>(std::lround(x))) < 128;
  };
  // Corners that fail (in glare, in deep shadow, or pulled away) are dropped, not the
  // board, as long as half of them hold.
  double dark_sum = 0.0, light_sum = 0.0;
  int counted = 0;
  std::vector<std::array<double, 4>> seen(g.size());
  std::vector<std::array<bool, 4>> dark(g.size());
  std::vector<bool> held(g.size(), true);
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!std::isfinite(g[i].x) || !std::isfinite(g[i].y) ||
        cv::norm(g[i] - start[i]) > 0.4 * spacing) {
      held[i] = false;
      continue;
    }
    for (int k = 0; k < 4; ++k) {
      seen[i][k] = grey_at(square_centres[4 * i + static_cast<std::size_t>(k)] + shift);
      dark[i][k] = printed_dark(i, k);
      (dark[i][k] ? dark_sum : light_sum) += seen[i][k];
    }
    ++counted;
  }
  if (counted == 0) return std::nullopt;
  const double contrast = (light_sum - dark_sum) / (2.0 * counted);
  if (!(contrast > 10.0)) return std::nullopt;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!held[i]) continue;
    double darkest_light = 255.0, lightest_dark = 0.0;
    for (int k = 0; k < 4; ++k) {
      if (dark[i][k])
        lightest_dark = std::max(lightest_dark, seen[i][k]);
      else
        darkest_light = std::min(darkest_light, seen[i][k]);
    }
    if (darkest_light - lightest_dark < 0.3 * contrast) held[i] = false;
  }
  BoardDetection det;
  std::vector<Eigen::Vector2d> all(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    all[i] = Eigen::Vector2d(g[i].x, g[i].y);
    if (held[i]) {
      det.ids.push_back(static_cast<int>(i));
      det.pixels.push_back(all[i]);
    } else if (std::isfinite(g[i].x) && std::isfinite(g[i].y) &&
               grey_at(g[i]) >= kSaturated) {
      ++det.dropped_glare;
    } else {
      ++det.dropped_shadow;
    }
  }
  if (2 * det.ids.size() < g.size()) return std::nullopt;
  if (!grid_is_smooth_where(all, held, spec.cols, spec.rows)) return std::nullopt;
  screen_corners(grey, window_half(spacing, 0.4), det);
  return det;
}

}  // namespace

bool chessboard_grid_is_smooth(const std::vector<Eigen::Vector2d>& pixels, int cols, int rows) {
  assert(pixels.size() == static_cast<size_t>(cols * rows));
  return grid_is_smooth_where(pixels, std::vector<bool>(pixels.size(), true), cols, rows);
}

std::optional<BoardDetection> detect_board(const cv::Mat& grey, const BoardSpec& spec,
                                           double time_budget_s) {
  PMCAL_THROW_UNLESS(!grey.empty() && grey.type() == CV_8UC1, InputError,
                     "board detection needs an 8-bit grey image; got {} x {} of OpenCV type {}",
                     grey.cols, grey.rows, grey.type());
  const Clock::time_point t0 = Clock::now();
  if (is_uniform(grey)) return std::nullopt;
  return spec.type == BoardSpec::Type::kChessboard
             ? detect_chessboard(grey, spec, time_budget_s, t0)
             : detect_charuco(grey, spec, time_budget_s, t0);
}

std::optional<BoardDetection> detect_board_near(const cv::Mat& grey, const BoardSpec& spec,
                                                const CameraModel& camera,
                                                const Eigen::Isometry3d& X_CT_predicted,
                                                double time_budget_s) {
  PMCAL_THROW_UNLESS(!grey.empty() && grey.type() == CV_8UC1, InputError,
                     "board detection needs an 8-bit grey image; got {} x {} of OpenCV type {}",
                     grey.cols, grey.rows, grey.type());
  const Clock::time_point t0 = Clock::now();
  const bool chessboard = spec.type == BoardSpec::Type::kChessboard;
  if (is_uniform(grey)) return std::nullopt;
  const int nx = chessboard ? spec.cols : spec.cols - 1, ny = chessboard ? spec.rows : spec.rows - 1;
  const std::vector<Eigen::Vector3d> corners_T = spec.corners();
  std::vector<cv::Point2f> predicted;
  const auto seen_at = [&](const Eigen::Vector3d& p_T) -> std::optional<cv::Point2f> {
    const Eigen::Vector3d p_C = X_CT_predicted * p_T;
    if (!(p_C.z() > 0.0)) return std::nullopt;
    const auto px = camera.project(p_C);
    if (!px || !px->allFinite()) return std::nullopt;
    return cv::Point2f(static_cast<float>(px->x()), static_cast<float>(px->y()));
  };
  for (const Eigen::Vector3d& p_T : corners_T) {
    const auto p = seen_at(p_T);
    if (!p) return std::nullopt;
    predicted.push_back(*p);
  }
  const float spacing = min_spacing(predicted, nx, ny);
  if (!(spacing > 3.0f)) return std::nullopt;
  // The printed board's outline, and the window searched: its box and a square or more.
  const Eigen::Vector2d tl = spec.top_left_T(), br = tl + spec.size();
  const std::array<Eigen::Vector3d, 4> outline_T = {
      Eigen::Vector3d(tl.x(), tl.y(), 0.0), Eigen::Vector3d(br.x(), tl.y(), 0.0),
      Eigen::Vector3d(br.x(), br.y(), 0.0), Eigen::Vector3d(tl.x(), br.y(), 0.0)};
  std::vector<cv::Point2f> outline;
  for (const Eigen::Vector3d& p_T : outline_T) {
    const auto p = seen_at(p_T);
    if (!p) return std::nullopt;
    outline.push_back(*p);
  }
  const cv::Rect frame(0, 0, grey.cols, grey.rows);
  const cv::Rect box = cv::boundingRect(outline) & frame;
  if (box.area() < 64) return std::nullopt;
  const int reach = static_cast<int>(std::ceil(std::max(12.0f, 1.2f * spacing)));

  if (!chessboard) {
    const cv::Rect window =
        cv::Rect(box.x - reach, box.y - reach, box.width + 2 * reach, box.height + 2 * reach) &
        frame;
    auto det = detect_charuco(grey(window), spec, time_budget_s, t0);
    if (!det) return std::nullopt;
    for (Eigen::Vector2d& p : det->pixels) p += Eigen::Vector2d(window.x, window.y);
    return det;
  }

  // The board's image, at about twice the frame's resolution, and its homography to the
  // frame through the predicted corners and outline (lens distortion averaged over it).
  float widest = 0.0f;
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c + 1 < nx; ++c)
      widest = std::max(widest, static_cast<float>(cv::norm(
                                    predicted[static_cast<std::size_t>(r * nx + c + 1)] -
                                    predicted[static_cast<std::size_t>(r * nx + c)])));
  const double ppm =
      std::min(2.0 * widest / spec.square, 2000.0 / std::max(br.x() - tl.x(), br.y() - tl.y()));
  const cv::Mat board = board_image(spec, ppm);
  std::vector<cv::Point2f> from, to = predicted;
  const auto board_pixel = [&](const Eigen::Vector3d& p_T) {
    return cv::Point2f(static_cast<float>((p_T.x() - tl.x()) * ppm - 0.5),
                       static_cast<float>((p_T.y() - tl.y()) * ppm - 0.5));
  };
  for (const Eigen::Vector3d& p_T : corners_T) from.push_back(board_pixel(p_T));
  for (const Eigen::Vector3d& p_T : outline_T) from.push_back(board_pixel(p_T));
  to.insert(to.end(), outline.begin(), outline.end());
  const cv::Mat H = cv::findHomography(from, to, 0);
  if (H.empty()) return std::nullopt;
  // The centres of the four squares around each corner, as predicted.
  std::vector<cv::Point2f> square_centres;
  for (const Eigen::Vector3d& p_T : corners_T)
    for (int k = 0; k < 4; ++k) {
      const double dx = (k & 1) ? 0.5 : -0.5, dy = (k & 2) ? 0.5 : -0.5;
      const auto p = seen_at(p_T + spec.square * Eigen::Vector3d(dx, dy, 0.0));
      if (!p) return std::nullopt;
      square_centres.push_back(*p);
    }
  auto det = chessboard_near(grey, spec, board, ppm, H, box, reach, predicted,
                             square_centres, spacing);
  if (!det || seconds_since(t0) > time_budget_s) return std::nullopt;
  return det;
}

}  // namespace pmcal
