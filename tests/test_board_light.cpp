// The board observer under uneven light: a soft shadow edge across the board, a saturated
// glare blob, vignetting and JPEG drawn over the renderer's images (image_effects.hpp),
// checked against the renderer's true corners and pose.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <random>

#include "i4_kernel.hpp"
#include "image_effects.hpp"
#include "pmcal/core/so3.hpp"
#include "pmcal/vision/observer.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;

namespace {

const i4::I4Model kModel;

const PluginLoader& loader() {
  static const PluginLoader l({PMCAL_TEST_PLUGIN_DIR}, false);
  return l;
}

/// The built-in I4 scene at pose X with `board` face up on a 0.3 m mast (as the default
/// experiment holds its ChArUco board), centred above E.
Scene scene_at(const Eigen::VectorXd& X, const std::string& board) {
  static const SceneFile file = default_scene("i4");
  Scene s;
  s.model = &kModel;
  s.xi = kModel.nominal().values();
  s.q = kModel.ikm(s.xi, X);
  s.setup.X_CB = file.X_BC.inverse();
  s.setup.X_ET = file.X_ET;
  s.camera = file.camera;
  s.board = parse_board_spec(board);
  const Eigen::Vector2d c = s.board.top_left_T() + s.board.size() / 2;
  s.setup.X_ET.translation() = Eigen::Vector3d(-c.x(), c.y(), 0.3);
  return s;
}

Eigen::VectorXd pose(double x, double y, double z, double t) {
  return (Eigen::VectorXd(4) << x, y, z, t).finished();
}

ObserverContext context_of(const Scene& s, bool with_setup) {
  ObserverContext c;
  c.model = s.model;
  c.xi = s.xi;
  c.camera = s.camera;
  c.board = s.board;
  if (with_setup) c.setup = s.setup;
  return c;
}

RenderOptions options(std::uint64_t seed) {
  RenderOptions o;
  o.supersampling = 3;
  o.blur_sigma_px = 0.7;
  o.noise_sd = 1.0;
  o.seed = seed;
  return o;
}

/// Pixel of board point (x_T, y_T) in rendering r.
cv::Point2d pixel_of(const Scene& s, const Rendering& r, double x, double y) {
  const auto p = s.camera.project(r.X_CT * Eigen::Vector3d(x, y, 0.0));
  REQUIRE(p);
  return {p->x(), p->y()};
}

/// Error of the measured pose against the truth, (dp, dw), and its chi-square over 6 dof.
double chi2_of(const BoardObservation& b, const Rendering& r) {
  Eigen::Matrix<double, 6, 1> e;
  e << b.X_CT.translation() - r.X_CT.translation(), log_so3(b.X_CT.linear() * r.X_CT.linear().transpose());
  return e.dot(board_covariance(b).ldlt().solve(e)) / 6;
}

/// The number N in "... N <what> ..." of a report line, or -1.
int count_of(const std::string& line, const std::string& what) {
  auto at = line.find(" " + what);
  if (at == std::string::npos) return -1;
  auto begin = at;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(line[begin - 1]))) --begin;
  return begin == at ? -1 : std::stoi(line.substr(begin, at - begin));
}

}  // namespace

TEST_CASE("plain images: no corner is dropped") {
  const auto board = load_observer(loader(), "board");
  for (const char* spec : {"charuco:8x6:0.05:0.037", "chessboard:7x4:0.04"}) {
    for (int k = 0; k < 3; ++k) {
      const Scene s = scene_at(pose(0.7 + 0.04 * k, -0.04 + 0.04 * k, -0.6, 0.02 * k), spec);
      const Rendering r = render(s, options(30 + k));
      const auto det = detect_board(r.image, s.board, 30.0);
      INFO(spec << " pose " << k);
      REQUIRE(det);
      CHECK(det->dropped_glare == 0);
      CHECK(det->dropped_shadow == 0);
    }
  }
}

TEST_CASE("a shadow edge and a glare blob across the board: its good corners measure it") {
  const auto board = load_observer(loader(), "board");
  for (const char* spec : {"charuco:8x6:0.05:0.037", "chessboard:7x4:0.04"}) {
    for (const bool with_setup : {false, true}) {
      const Scene s = scene_at(pose(0.74, 0.02, -0.6, 0.03), spec);
      const Rendering r = render(s, options(41));
      // The shadow's edge across the board's middle, the glare on its first quarter.
      const Eigen::Vector2d size = s.board.size(), tl = s.board.top_left_T();
      testing::ImageEffects e;
      e.shadow_depth = 0.6;
      e.shadow_width_px = 3.0;
      e.shadow_point = pixel_of(s, r, tl.x() + 0.55 * size.x(), tl.y() + 0.5 * size.y());
      const cv::Point2d along = pixel_of(s, r, tl.x() + 0.45 * size.x(), tl.y() + size.y()) - e.shadow_point;
      e.shadow_angle = std::atan2(along.y, along.x);
      e.glare_centre = pixel_of(s, r, tl.x() + 0.25 * size.x(), tl.y() + 0.3 * size.y());
      e.glare_peak = 400.0;
      e.glare_radius_px = 0.05 * cv::norm(pixel_of(s, r, tl.x(), tl.y()) -
                                          pixel_of(s, r, tl.x() + size.x(), tl.y()));
      e.vignetting = 0.3;
      e.jpeg_quality = 80;
      const cv::Mat image = testing::apply_effects(r.image, e);
      Sample sample;
      sample.image = "light";
      sample.q = s.q;
      const ObserverReport report = board->observe(context_of(s, with_setup), image, sample, nullptr);
      INFO(spec << (with_setup ? " near its prediction: " : " whole frame: ")
                << fmt::format("{}", fmt::join(report.missing, "; ")));
      const bool chessboard = s.board.type == BoardSpec::Type::kChessboard;
      if (chessboard && !with_setup) {
        // The whole-frame chessboard search needs every corner: a glare that hides some
        // refuses it. (The observer looks near the prediction once the camera is located.)
        CHECK_FALSE(sample.board);
        continue;
      }
      REQUIRE(sample.board);
      REQUIRE(report.missing.size() == 1);
      if (chessboard) {
        // Corners in the glare were dropped, and said so.
        CHECK(count_of(report.missing[0], "in glare") > 0);
      } else {
        // The markers in the glare are not found: nor are the corners between them.
        const auto det = detect_board(image, s.board, 30.0);
        REQUIRE(det);
        CHECK(det->ids.size() + 8 < s.board.corners().size());
      }
      // Every corner kept is where the renderer put it (a biased one would be out by
      // tenths of a pixel), and the pose is within its covariance.
      const auto det = with_setup ? std::optional<BoardDetection>{} : detect_board(image, s.board, 30.0);
      if (det) {
        double worst = 0.0;
        for (std::size_t i = 0; i < det->ids.size(); ++i)
          worst = std::max(worst, (det->pixels[i] - r.corner_pixels[static_cast<std::size_t>(det->ids[i])]).norm());
        CHECK(worst < 0.5);
      }
      // (A chi-square/6 of 5 is 30 over 6 dof: p = 4e-5 for an honest covariance. The
      // chessboard with a sharp shadow edge across it gives 3.8 near its prediction.)
      CHECK(chi2_of(*sample.board, r) < 5.0);
    }
  }
}

TEST_CASE("a board mostly in glare is refused with the reason") {
  const auto board = load_observer(loader(), "board");
  const Scene s = scene_at(pose(0.74, 0.02, -0.6, 0.03), "charuco:8x6:0.05:0.037");
  const Rendering r = render(s, options(43));
  const Eigen::Vector2d size = s.board.size(), tl = s.board.top_left_T();
  testing::ImageEffects e;
  e.glare_centre = pixel_of(s, r, tl.x() + 0.5 * size.x(), tl.y() + 0.5 * size.y());
  e.glare_peak = 2000.0;
  e.glare_radius_px = 0.5 * cv::norm(pixel_of(s, r, tl.x(), tl.y()) - pixel_of(s, r, tl.x() + size.x(), tl.y()));
  const cv::Mat image = testing::apply_effects(r.image, e);
  Sample sample;
  sample.image = "glare";
  sample.q = s.q;
  const ObserverReport report = board->observe(context_of(s, false), image, sample, nullptr);
  INFO(fmt::format("{}", fmt::join(report.missing, "; ")));
  CHECK_FALSE(sample.board);
  REQUIRE_FALSE(report.missing.empty());
  const std::string& why = report.missing.back();
  CHECK((why.find("in glare") != std::string::npos || why.find("corner area") != std::string::npos ||
         why.find("board not found") != std::string::npos));
}
