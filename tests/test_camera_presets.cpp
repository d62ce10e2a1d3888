// Camera calibration through the renderer's board views (render_board) on its lab and
// workshop presets, and with a shadow edge and glare drawn over them (image_effects.hpp),
// against the true intrinsics; and view sets too alike in orientation refused.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <random>

#include "image_effects.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/vision/camera_calibration.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;

namespace {

CameraModel camera_with_distortion() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.K << 520.0, 0.0, 322.5, 0.0, 518.0, 236.25, 0.0, 0.0, 1.0;
  c.distortion = (Eigen::VectorXd(5) << -0.25, 0.08, 0.0008, -0.0005, 0.0).finished();
  return c;
}

/// X_CT looking at the board's centre from `distance`, tilted by `tilt_x`, `tilt_y`,
/// turned by `roll` about the optical axis (rad), its centre shifted by `shift_C` (m).
Eigen::Isometry3d board_pose(const BoardSpec& spec, double distance, double tilt_x, double tilt_y,
                             double roll, Eigen::Vector2d shift_C = {0, 0}) {
  const Eigen::Vector3d centre_T = 0.5 * spec.corners().back();
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear() = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  X_CT.translation() = Eigen::Vector3d(shift_C.x(), shift_C.y(), distance) - X_CT.linear() * centre_T;
  return X_CT;
}

/// How a view is made: the renderer's realism preset, or plain with effects drawn over it.
enum class Look { kPlain, kFxLab, kFxWorkshop, kLab, kWorkshop };

const char* name_of(Look look) {
  const char* names[] = {"plain", "fx-lab", "fx-workshop", "lab", "workshop"};
  return names[static_cast<int>(look)];
}

/// render_board's view at X_CT.
cv::Mat view(const CameraModel& camera, const BoardSpec& spec, const Eigen::Isometry3d& X_CT,
             std::uint64_t seed, Look look) {
  RenderOptions o;
  o.supersampling = 2;
  o.blur_sigma_px = 0.7;
  o.noise_sd = 1.0;
  o.seed = seed;
  if (look == Look::kLab) o.realism = Realism::kLab;
  if (look == Look::kWorkshop) o.realism = Realism::kWorkshop;
  const Rendering r = render_board(camera, spec, X_CT, o);
  if (look != Look::kFxLab && look != Look::kFxWorkshop) return r.image;
  std::vector<cv::Point2f> px;
  for (const Eigen::Vector2d& p : r.corner_pixels)
    px.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  std::mt19937_64 rng(seed);
  return testing::apply_effects(
      r.image, testing::random_effects(look == Look::kFxWorkshop, cv::boundingRect(px), rng));
}

const std::vector<std::array<double, 6>> kPoses = {
    {0.55, 0.0, 0.0, 0.0, 0.0, 0.0},      {0.5, 0.45, 0.0, 0.1, 0.04, 0.0},
    {0.5, -0.45, 0.1, -0.1, -0.04, 0.02}, {0.55, 0.0, 0.5, 0.3, 0.0, 0.05},
    {0.5, 0.1, -0.5, -0.3, 0.03, -0.04},  {0.45, 0.3, 0.3, 1.4, 0.08, 0.06},
    {0.6, -0.3, -0.3, 3.0, -0.08, -0.05}, {0.5, 0.25, -0.3, -1.6, 0.08, -0.06},
    {0.5, -0.35, 0.35, 0.8, -0.06, 0.05}, {0.55, 0.4, -0.2, -2.4, 0.05, -0.03}};

}  // namespace

TEST_CASE("camera calibration through lab and workshop views: the truth within 3 sd") {
  const CameraModel truth = camera_with_distortion();
  for (const char* board : {"chessboard:9x6:0.03", "charuco:10x7:0.03:0.022"}) {
    const BoardSpec spec = parse_board_spec(board);
    for (const Look look : {Look::kFxWorkshop, Look::kLab, Look::kWorkshop}) {
      std::vector<CalibrationView> views;
      for (std::size_t k = 0; k < kPoses.size(); ++k) {
        const auto& p = kPoses[k];
        views.push_back({fmt::format("view {}", k),
                         view(truth, spec, board_pose(spec, p[0], p[1], p[2], p[3], {p[4], p[5]}),
                              200 + k, look)});
      }
      const CameraCalibration cal = calibrate_camera(spec, views);
      INFO(board << " " << name_of(look) << ": " << cal.stats.views.size()
                 << " views used, rms " << cal.stats.rms_px << " px");
      CHECK(cal.stats.views.size() >= 6);  // glare can hide part of a chessboard: view skipped
      const double want[5] = {truth.K(0, 0), truth.K(1, 1), truth.K(0, 2), truth.K(1, 2),
                              truth.distortion[0]};
      const double got[5] = {cal.camera.K(0, 0), cal.camera.K(1, 1), cal.camera.K(0, 2),
                             cal.camera.K(1, 2), cal.camera.distortion[0]};
      for (int i = 0; i < 5; ++i) {
        INFO("intrinsic " << i << ": " << got[i] << " truth " << want[i] << " sd "
                          << cal.stats.intrinsics_sd[i]);
        CHECK(std::abs(got[i] - want[i]) < 3 * cal.stats.intrinsics_sd[i]);
        CHECK(cal.stats.intrinsics_sd[i] < (i < 4 ? 3.0 : 0.02));  // and not vacuous
      }
    }
  }
}

TEST_CASE("camera calibration refuses views too alike in orientation, naming the spread") {
  const CameraModel truth = camera_with_distortion();
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.03");
  // Seven nearly identical views (issue 15's case), and seven of a board moved parallel to
  // the image: neither tells the focal length from the distance.
  for (const bool moved : {false, true}) {
    std::vector<CalibrationView> views;
    for (int k = 0; k < 7; ++k) {
      const double s = 0.01 * (k - 3);
      const Eigen::Isometry3d X_CT =
          moved ? board_pose(spec, 0.5 + 2 * s, 0.0, 0.0, 0.0, {4 * s, 2 * s})
                : board_pose(spec, 0.5 + 0.1 * s, 0.1 * s, -0.1 * s, 0.0, {0.1 * s, 0.0});
      views.push_back({fmt::format("view {}", k), view(truth, spec, X_CT, 300 + k, Look::kPlain)});
    }
    INFO((moved ? "moved parallel" : "nearly identical"));
    CHECK_THROWS_AS(calibrate_camera(spec, views), InputError);
    CHECK_THROWS_WITH(calibrate_camera(spec, views), Catch::Contains("too alike in orientation"));
  }
}
