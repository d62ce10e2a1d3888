// The renderer's realism presets (docs/rendering.md): plain unchanged, bodies hiding
// rods, shadows on the board, seeding and JPEG.
#include <cstdint>

#include "builtin_kernels.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;

namespace {

const i4::I4Model& i4_model() {
  static const i4::I4Model model;
  return model;
}

/// The built-in I4 scene at pose X.
Scene i4_scene(const Eigen::Vector4d& X) {
  const SceneFile file = default_scene("i4");
  Scene scene;
  scene.model = &i4_model();
  scene.xi = i4_model().nominal().values();
  scene.q = i4_model().ikm(scene.xi, X);
  scene.setup.X_CB = file.X_BC.inverse();
  scene.setup.X_ET = file.X_ET;
  scene.camera = file.camera;
  scene.board = file.board;
  return scene;
}

/// FNV-1a over the pixels.
std::uint64_t checksum(const cv::Mat& image) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      h ^= image.at<std::uint8_t>(y, x);
      h *= 0x100000001b3ULL;
    }
  return h;
}

const Eigen::Vector4d kOffCentre(0.85, 0.08, -0.5, 0.03);

}  // namespace

TEST_CASE("realism plain: the image is the one rendered before the realism presets existed") {
  RenderOptions o;
  o.supersampling = 2;
  o.blur_sigma_px = 0.6;
  o.noise_sd = 2.0;
  o.seed = 7;
  const Rendering r = render(i4_scene(kOffCentre), o);
  // Recorded with the renderer of commit f546d16, before the realism change.
  CHECK(checksum(r.image) == 0xfe66de75119f8747ULL);
}
