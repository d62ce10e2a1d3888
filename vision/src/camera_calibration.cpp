#include "pmcal/vision/camera_calibration.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

/// Board corners matched to their pixels, one entry per usable view.
struct Correspondences {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<std::string> views, skipped;
  cv::Size size;
};

Correspondences find_corners(const BoardSpec& spec, const std::vector<CalibrationView>& views,
                             const CameraCalibrationOptions& options) {
  const std::vector<Eigen::Vector3d> p_T = spec.corners();
  Correspondences c;
  for (const CalibrationView& view : views) {
    if (c.size.empty()) c.size = view.grey.size();
    PMCAL_THROW_UNLESS(view.grey.size() == c.size, InputError,
                       "image '{}' is {} x {} pixels, '{}' is {} x {}", view.name, view.grey.cols,
                       view.grey.rows, views.front().name, c.size.width, c.size.height);
    const std::optional<BoardDetection> det =
        detect_board(view.grey, spec, options.detection_budget_s);
    if (!det || (spec.type == BoardSpec::Type::kCharuco && det->ids.size() < 6)) {
      c.skipped.push_back(view.name);
      continue;
    }
    if (options.release_object && det->ids.size() != p_T.size()) {
      c.skipped.push_back(view.name + " (board partly seen)");
      continue;
    }
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> q;
    for (std::size_t i = 0; i < det->ids.size(); ++i) {
      const Eigen::Vector3d& p = p_T[static_cast<std::size_t>(det->ids[i])];
      o.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
      q.emplace_back(static_cast<float>(det->pixels[i].x()),
                     static_cast<float>(det->pixels[i].y()));
    }
    c.object.push_back(std::move(o));
    c.image.push_back(std::move(q));
    c.views.push_back(view.name);
  }
  return c;
}

/// Largest angle (deg) between the board normals z_T of two views.
double orientation_spread_deg(const std::vector<cv::Mat>& rvecs) {
  std::vector<cv::Vec3d> normals;
  for (const cv::Mat& r : rvecs) {
    cv::Mat R;
    cv::Rodrigues(r, R);
    R.convertTo(R, CV_64F);
    normals.emplace_back(R.at<double>(0, 2), R.at<double>(1, 2), R.at<double>(2, 2));
  }
  double widest = 0.0;
  for (std::size_t i = 0; i < normals.size(); ++i)
    for (std::size_t j = i + 1; j < normals.size(); ++j)
      widest = std::max(widest, std::atan2(cv::norm(normals[i].cross(normals[j])),
                                           normals[i].dot(normals[j])));
  return widest * 180.0 / M_PI;
}

/// Jackknife sd of fx (Efron's delete-a-group): calibrations without one group of views.
double jackknife_fx_sd(const Correspondences& c, int flags, const cv::TermCriteria& criteria,
                       const cv::Mat& K_all, const cv::Mat& D_all) {
  const std::size_t n = c.views.size();
  const std::size_t groups = std::min<std::size_t>(n, 12);
  std::vector<double> fx;
  for (std::size_t g = 0; g < groups; ++g) {
    Correspondences rest;
    for (std::size_t v = 0; v < n; ++v)
      if (v % groups != g) {
        rest.object.push_back(c.object[v]);
        rest.image.push_back(c.image[v]);
      }
    cv::Mat K = K_all.clone(), D = D_all.clone();
    std::vector<cv::Mat> rvecs, tvecs;
    try {
      cv::calibrateCamera(rest.object, rest.image, c.size, K, D, rvecs, tvecs,
                          flags | cv::CALIB_USE_INTRINSIC_GUESS, criteria);
    } catch (const cv::Exception&) {
      return INFINITY;  // a subset that cannot be solved: fx is not determined
    }
    fx.push_back(K.at<double>(0, 0));
  }
  double mean = 0.0, sum = 0.0;
  for (const double f : fx) mean += f / static_cast<double>(groups);
  for (const double f : fx) sum += (f - mean) * (f - mean);
  return std::sqrt(static_cast<double>(groups - 1) / static_cast<double>(groups) * sum);
}

}  // namespace

CameraCalibration calibrate_camera(const BoardSpec& spec, const std::vector<CalibrationView>& views,
                                   const CameraCalibrationOptions& options) {
  const Correspondences c = find_corners(spec, views, options);
  PMCAL_THROW_UNLESS(c.views.size() >= 3, InputError,
                     "board '{}' found in {} usable images; camera calibration needs at least 3{}",
                     spec.text(), c.views.size(),
                     c.skipped.empty() ? std::string()
                                       : fmt::format(" (skipped: {})", fmt::join(c.skipped, ", ")));
  const int flags = options.fix_k3 ? cv::CALIB_FIX_K3 : 0;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12);
  cv::Mat K, D, sd_intrinsics, sd_extrinsics, per_view, sd_object;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<cv::Point3f> new_object;
  double rms = 0;
  try {
    if (options.release_object) {
      // The board's geometry identified with the camera (Strobl and Hirzinger's method):
      // corner (0, 0) and the last corner of the first row stay fixed, setting the scale.
      const int fixed = spec.type == BoardSpec::Type::kChessboard ? spec.cols - 1 : spec.cols - 2;
      rms = cv::calibrateCameraRO(c.object, c.image, c.size, fixed, K, D, rvecs, tvecs, new_object,
                                  sd_intrinsics, sd_extrinsics, sd_object, per_view, flags,
                                  criteria);
    } else {
      rms = cv::calibrateCamera(c.object, c.image, c.size, K, D, rvecs, tvecs, sd_intrinsics,
                                sd_extrinsics, per_view, flags, criteria);
    }
  } catch (const cv::Exception& e) {
    throw NumericalError(fmt::format("camera calibration failed: {}", e.err));
  }
  PMCAL_THROW_UNLESS(std::isfinite(rms) && cv::checkRange(K) && cv::checkRange(D), NumericalError,
                     "camera calibration gave a non-finite result (rms {})", rms);

  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  CameraCalibration out;
  out.orientation_spread_deg = orientation_spread_deg(rvecs);
  PMCAL_THROW_UNLESS(
      out.orientation_spread_deg >= options.min_orientation_spread_deg, InputError,
      "the {} usable views of board '{}' are too alike in orientation: their board planes are "
      "within {:.1f} deg of each other (least {:.0f} deg), which leaves the focal length and the "
      "board's distance undetermined (fx {:.0f} px came out); add views with the board tilted by "
      "20 to 40 deg about different axes",
      c.views.size(), spec.text(), out.orientation_spread_deg, options.min_orientation_spread_deg,
      K.at<double>(0, 0));
  out.skipped = c.skipped;
  CameraModel& camera = out.camera;
  camera.width = c.size.width;
  camera.height = c.size.height;
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) camera.K(r, col) = K.at<double>(r, col);
  const cv::Mat d = D.reshape(1, static_cast<int>(D.total()));
  camera.distortion.resize(d.rows);
  for (int i = 0; i < d.rows; ++i) camera.distortion[i] = d.at<double>(i);

  CameraCalibrationStats& stats = out.stats;
  stats.rms_px = rms;
  stats.views = c.views;
  stats.board = spec.text();
  for (int i = 0; i < static_cast<int>(per_view.total()); ++i)
    stats.per_view_rms_px.push_back(per_view.at<double>(i));
  const int n_sd = std::min(static_cast<int>(sd_intrinsics.total()),
                            4 + static_cast<int>(camera.distortion.size()));
  // OpenCV 4.6 estimates the residual variance as the sum of squares over (N - k), N the
  // corners and k the unknowns, where there are 2N residuals: rescaled to (2N - k).
  double corners = 0.0;
  for (const auto& view : c.image) corners += static_cast<double>(view.size());
  double unknowns = 6.0 * static_cast<double>(c.views.size());
  sd_intrinsics.convertTo(sd_intrinsics, CV_64F);
  for (int i = 0; i < static_cast<int>(sd_intrinsics.total()); ++i)
    unknowns += sd_intrinsics.at<double>(i) > 0.0;  // fixed ones have sd 0
  // (Not with --release-object, whose board points add unknowns: OpenCV's sd kept.)
  const double rescale =
      !options.release_object && corners > unknowns ? std::sqrt((corners - unknowns) / (2.0 * corners - unknowns)) : 1.0;
  stats.intrinsics_sd.resize(n_sd);
  for (int i = 0; i < n_sd; ++i) stats.intrinsics_sd[i] = rescale * sd_intrinsics.at<double>(i);
  if (!options.release_object && c.views.size() >= 4) {
    // OpenCV's sd comes from the curvature at the solution; when the views barely
    // determine fx it can be many times too small (fx 2639 +- a few px for a 774 px lens
    // from seven near-identical views). The jackknife measures the spread directly.
    out.fx_jackknife_sd = jackknife_fx_sd(c, flags, criteria, K, D);
    const double fx = K.at<double>(0, 0), sd_fx = stats.intrinsics_sd[0];
    PMCAL_THROW_UNLESS(
        out.fx_jackknife_sd <= 0.05 * fx, InputError,
        "the {} usable views of board '{}' do not determine the focal length: leaving out one "
        "view at a time moves fx {:.0f} px by {:.0f} px (sd), more than 5 %; add views with the "
        "board tilted by 20 to 40 deg about different axes and at different distances",
        c.views.size(), spec.text(), fx, out.fx_jackknife_sd);
    if (out.fx_jackknife_sd > 3 * sd_fx && out.fx_jackknife_sd > 0.005 * fx)
      out.warnings.push_back(fmt::format(
          "the sd of fx ({:.2f} px) is {:.0f} times smaller than its jackknife spread over the "
          "views ({:.2f} px): trust the latter; more views, tilted differently, would narrow it",
          sd_fx, out.fx_jackknife_sd / sd_fx, out.fx_jackknife_sd));
  }
  for (const cv::Point3f& p : new_object) stats.board_points_T.emplace_back(p.x, p.y, p.z);
  sd_object.convertTo(sd_object, CV_64F);
  for (int i = 0; i + 2 < static_cast<int>(sd_object.total()); i += 3)
    stats.board_points_sd.emplace_back(sd_object.at<double>(i), sd_object.at<double>(i + 1),
                                       sd_object.at<double>(i + 2));
  return out;
}

}  // namespace pmcal
