// The POV-Ray path (povray.hpp): its camera against CameraModel (board corners found by
// pmcal's detector on the true corner pixels, rod edges on the true limb lines, eq. 6),
// its errors, and `pmcal render --engine povray`. Cases that need povray SKIP without it.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "cli_helpers.hpp"
#include "i4_kernel.hpp"
#include "i4_render_scene.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/vision/board.hpp"
#include "pmcal/vision/povray.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using namespace pmcal;
using testing::i4_model;
using testing::i4_scene;

namespace {

bool have_povray() { return !find_povray().empty(); }

#define SKIP_WITHOUT_POVRAY()                                                         \
  if (!have_povray()) {                                                               \
    WARN("povray not found (Debian package `povray`): this POV-Ray case is skipped"); \
    return;                                                                           \
  }

/// Bilinear sample of an 8-bit image.
double sample(const cv::Mat& img, const Eigen::Vector2d& p) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y()));
  const double fx = p.x() - x0, fy = p.y() - y0;
  const auto at = [&](int y, int x) { return static_cast<double>(img.at<std::uint8_t>(y, x)); };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
         fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

/// Distance of pixel p to the image segment of a rod's axis.
double distance_to_axis(const CameraModel& camera, const RodTruth& rod, const Eigen::Vector2d& p) {
  const Eigen::Vector2d a = *camera.project(rod.A_C), b = *camera.project(rod.B_C);
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (a + t * (b - a) - p).norm();
}

/// The message of the InputError that `f` throws ("" if it throws none).
template <class F>
std::string input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const Eigen::Vector4d kOffCentre(0.85, 0.08, -0.5, 0.03);

}  // namespace

TEST_CASE("povray: board corners found by pmcal's detector lie on the true corner pixels") {
  SKIP_WITHOUT_POVRAY();
  // An off-centre principal point and unequal focal lengths: every term of the camera counts.
  Scene scene = i4_scene(kOffCentre);
  scene.camera.K(0, 2) += 17.3;
  scene.camera.K(1, 2) -= 11.6;
  scene.camera.K(1, 1) *= 1.02;
  const fs::path dir = testing::scratch_dir("povray_board");
  const Rendering r = render_povray(scene, RenderOptions{}, PovrayOptions{}, dir, "board");
  REQUIRE(r.image.type() == CV_8UC1);
  REQUIRE(r.image.size() == cv::Size(scene.camera.width, scene.camera.height));
  const std::optional<BoardDetection> found = detect_board(r.image, scene.board, 2.0);
  REQUIRE(found);
  REQUIRE(found->ids.size() == r.corner_pixels.size());
  double sum = 0.0, worst = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < found->ids.size(); ++k) {
    const Eigen::Vector2d e = found->pixels[k] - r.corner_pixels[found->ids[k]];
    sum += e.squaredNorm();
    worst = std::max(worst, e.norm());
    mean += e / found->ids.size();
  }
  const double rms = std::sqrt(sum / found->ids.size());
  WARN("POV-Ray board corners: RMS " << rms << " px, worst " << worst << " px, mean offset ("
                                     << mean.x() << ", " << mean.y() << ") px");
  CHECK(rms < 0.15);
  CHECK(worst < 0.3);
  CHECK(mean.norm() < 0.1);  // a half-pixel convention error would show here
  fs::remove_all(dir);
}

namespace {

/// Where the grey level, walking from c along n, first crosses halfway between its value
/// at c (on the axis) and at `reach` px (the floor beside the rod), to 0.01 px; and the
/// step between the two.
std::pair<double, double> edge_along(const cv::Mat& image, const Eigen::Vector2d& c,
                                     const Eigen::Vector2d& n, double reach) {
  const double inside = sample(image, c), outside = sample(image, c + reach * n);
  const double level = (inside + outside) / 2;
  for (double t = 0.01; t < reach; t += 0.01) {
    const double a = sample(image, c + (t - 0.01) * n) - level,
                 b = sample(image, c + t * n) - level;
    if ((a > 0) != (b > 0)) return {t - 0.01 + 0.01 * a / (a - b), std::abs(inside - outside)};
  }
  return {NAN, std::abs(inside - outside)};
}

struct LimbErrors {
  std::vector<double> edge;     ///< found edge minus true limb, px, + outward
  std::vector<double> midline;  ///< midpoint of the two edges minus the limbs' midpoint, px
};

/// At cross-sections of every rod clear of the others, the rod's two edges against its
/// true limb lines h1, h2 (eq. 6) as pixel lines.
LimbErrors limb_errors(const CameraModel& camera, const Rendering& r) {
  const Eigen::Matrix3d K_inv_T = camera.K.inverse().transpose();
  LimbErrors out;
  for (const RodTruth& rod : r.rods)
    for (const double s : {0.15, 0.25, 0.35, 0.45}) {  // the board hides the platform ends
      const Eigen::Vector2d c = *camera.project(rod.A_C + s * (rod.B_C - rod.A_C));
      bool clear = true;
      for (const RodTruth& other : r.rods)
        clear = clear && (other.rod == rod.rod || distance_to_axis(camera, other, c) > 14.0);
      if (!clear) continue;
      // Both limbs along one normal n (they are nearly parallel): signed positions along n.
      Eigen::Vector3d l1 = K_inv_T * rod.h1_C, l2 = K_inv_T * rod.h2_C;
      l1 /= l1.head<2>().norm();
      l2 /= l2.head<2>().norm();
      const Eigen::Vector2d n = l1.head<2>();
      const double p1 = -l1.dot(c.homogeneous());  // along n from c, to limb 1
      const double p2 = -l2.dot(c.homogeneous()) * (l2.head<2>().dot(n) > 0 ? 1.0 : -1.0);
      const double lo = std::min(p1, p2), hi = std::max(p1, p2);
      const auto [e_hi, step_hi] = edge_along(r.image, c, n, hi + 3.0);
      const auto [e_lo, step_lo] = edge_along(r.image, c, -n, -lo + 3.0);
      INFO("rod " << rod.rod << " at " << s << ": edges at " << -e_lo << ", " << e_hi
                  << " px along n, limbs at " << lo << ", " << hi << "; steps " << step_lo << ", "
                  << step_hi);
      REQUIRE(std::isfinite(e_hi + e_lo));
      CHECK(std::min(step_lo, step_hi) > 10.0);
      out.edge.push_back(e_hi - hi);
      out.edge.push_back(e_lo + lo);
      out.midline.push_back((e_hi - e_lo) / 2 - (hi + lo) / 2);
    }
  return out;
}

std::string summary(const std::vector<double>& v, double* worst, double* mean) {
  double sum = 0.0;
  *worst = *mean = 0.0;
  for (const double e : v) sum += e * e, *worst = std::max(*worst, std::abs(e)), *mean += e;
  *mean /= v.size();
  return fmt::format("RMS {:.3f} px, mean {:.3f} px, worst {:.3f} px over {}",
                     std::sqrt(sum / v.size()), *mean, *worst, v.size());
}

}  // namespace

TEST_CASE("povray: rod edges lie on the true limb lines (eq. 6)") {
  SKIP_WITHOUT_POVRAY();
  const Scene scene = i4_scene(kOffCentre);
  const fs::path dir = testing::scratch_dir("povray_rods");
  // Flat (self-lit, uniform) rods: their edges are the limbs. Polished metal ones darken
  // toward the limbs (they mirror the floor): the edges move inward, both sides alike, so
  // the midline stays.
  for (const auto finish : {PovrayOptions::RodFinish::kFlat, PovrayOptions::RodFinish::kMetal}) {
    const bool flat = finish == PovrayOptions::RodFinish::kFlat;
    PovrayOptions options;
    options.clutter = false;  // a plain floor behind the rods: their edges are against it
    options.rod_finish = finish;
    options.linear_output = flat;  // sRGB output moves an edge toward its dark side
    const Rendering r = render_povray(scene, RenderOptions{}, options, dir, "rods");
    const LimbErrors e = limb_errors(scene.camera, r);
    REQUIRE(e.midline.size() >= 12);
    double worst = 0.0, mean = 0.0;
    WARN("POV-Ray " << (flat ? "flat" : "metal") << " rods: edges - limbs "
                    << summary(e.edge, &worst, &mean));
    CHECK(worst < (flat ? 0.3 : 1.5));
    CHECK(std::abs(mean) < (flat ? 0.1 : 1.0));
    WARN("POV-Ray " << (flat ? "flat" : "metal") << " rods: midline of the edges - of the limbs "
                    << summary(e.midline, &worst, &mean));
    CHECK(worst < (flat ? 0.3 : 0.6));  // metal: lit from one side
    CHECK(std::abs(mean) < 0.1);
  }
  fs::remove_all(dir);
}

TEST_CASE("povray: a distorted camera, a missing or failing povray are errors naming them") {
  const fs::path dir = testing::scratch_dir("povray_errors");
  Scene scene = i4_scene(kOffCentre);
  PovrayOptions options;
  // A distortion POV-Ray cannot render: refused before anything is written.
  Scene distorted = scene;
  distorted.camera.distortion = Eigen::Vector4d(-0.2, 0.05, 0.0, 0.0);
  CHECK_THAT(input_error([&] { render_povray(distorted, RenderOptions{}, options, dir, "d"); }),
             Catch::Contains("lens distortion"));
  CHECK_FALSE(fs::exists(dir / "d.pov"));
  // No such program.
  options.executable = (dir / "no-povray-here").string();
  CHECK_THAT(input_error([&] { render_povray(scene, RenderOptions{}, options, dir, "m"); }),
             Catch::Contains("image 'm': povray not found"));
  // A program that fails: its exit status and the image are named.
  const fs::path failing = testing::write_file(
      dir, "failing-povray", "#!/bin/sh\necho 'Parse Error: something is wrong' >&2\nexit 3\n");
  fs::permissions(failing, fs::perms::owner_all);
  options.executable = failing.string();
  CHECK_THAT(input_error([&] { render_povray(scene, RenderOptions{}, options, dir, "f"); }),
             Catch::Contains("image 'f': povray exited with status 3: Parse Error"));
  // A program that succeeds without writing an image.
  const fs::path silent = testing::write_file(dir, "silent-povray", "#!/bin/sh\nexit 0\n");
  fs::permissions(silent, fs::perms::owner_all);
  options.executable = silent.string();
  CHECK_THAT(input_error([&] { render_povray(scene, RenderOptions{}, options, dir, "s"); }),
             Catch::Contains("image 's': povray wrote no 1024 x 768 image"));
  fs::remove_all(dir);
}

TEST_CASE("pmcal render --engine povray: the images, and the same truth as the own renderer") {
  SKIP_WITHOUT_POVRAY();
  const fs::path dir = testing::scratch_dir("povray_cli");
  const fs::path scene =
      testing::write_file(dir, "scene.yaml",
                          "mechanism: i4\nrender: {supersampling: 1, noise_sd: 1.0, seed: 3}\n"
                          "joints:\n  - [-0.0525, 0.1293, -0.0525, 0.1317]\n");
  const testing::Run own = testing::run_pmcal_in(
      dir, fmt::format("render '{}' -o '{}'", scene.string(), (dir / "own").string()));
  REQUIRE(own.exit_code == 0);
  const testing::Run pov = testing::run_pmcal_in(
      dir,
      fmt::format("render '{}' -o '{}' --engine povray", scene.string(), (dir / "pov").string()));
  INFO(pov.err);
  REQUIRE(pov.exit_code == 0);
  CHECK(read_text_file(dir / "pov" / "truth.csv") == read_text_file(dir / "own" / "truth.csv"));
  CHECK(read_text_file(dir / "pov" / "joints.csv") == read_text_file(dir / "own" / "joints.csv"));
  const cv::Mat image = cv::imread((dir / "pov" / "0.png").string(), cv::IMREAD_UNCHANGED);
  REQUIRE(image.type() == CV_8UC1);
  CHECK(image.cols == 1024);
  CHECK_FALSE(fs::exists(dir / "pov" / ".povray-work"));  // scene files removed
  // An unknown engine is refused.
  const testing::Run bad = testing::run_pmcal_in(
      dir,
      fmt::format("render '{}' -o '{}' --engine blender", scene.string(), (dir / "bad").string()));
  CHECK(bad.exit_code != 0);
  CHECK_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}
