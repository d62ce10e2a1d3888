// The renderer's realism presets (docs/rendering.md): plain unchanged, bodies hiding
// rods, shadows on the board, seeding and JPEG.
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>

#include "builtin_kernels.hpp"
#include "i4_render_scene.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;
using testing::i4_model;
using testing::i4_scene;

namespace {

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

RenderOptions preset(Realism realism, std::uint64_t seed) {
  RenderOptions o;
  o.supersampling = 2;
  o.realism = realism;
  o.seed = seed;
  return o;
}

/// A box in the base frame, its frame S at X_BS.
Body box(const Eigen::Isometry3d& X_BS, const Eigen::Vector3d& size) {
  Body b;
  b.name = "test box";
  b.X_FS = X_BS;
  b.size = size;
  return b;
}

/// A frame at p whose z axis is along unit n.
Eigen::Isometry3d frame_along(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), n).toRotationMatrix();
  X.translation() = p;
  return X;
}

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

TEST_CASE("realism: a body between the camera and a rod hides the part of it behind the body") {
  const Scene scene = i4_scene(kOffCentre);
  const Rendering bare = render(scene, preset(Realism::kLab, 1));
  // A rod seen whole (none of it behind the board or another rod).
  std::size_t k_rod = 0;
  for (std::size_t k = 0; k < bare.rods.size(); ++k)
    if (bare.rods[k].visible_fraction > bare.rods[k_rod].visible_fraction) k_rod = k;
  const RodTruth& rod = bare.rods[k_rod];
  REQUIRE(rod.visible_fraction == 1.0);
  const Eigen::Isometry3d X_BC = scene.setup.X_CB.inverse();
  // A thin plate halfway from C to the rod's midpoint M, facing C, as long as `half`
  // across the view and wide: it hides the rod points whose ray from C crosses it.
  const Eigen::Vector3d M = 0.5 * (rod.A_C + rod.B_C), m = M.normalized();
  const double s = 0.5;
  const Eigen::Vector3d e_x = (rod.u_C - rod.u_C.dot(m) * m).normalized(), e_y = m.cross(e_x);
  const double half_x = 0.1, half_y = 0.2;
  Eigen::Isometry3d X_CS = Eigen::Isometry3d::Identity();
  X_CS.linear() << e_x, e_y, m;
  X_CS.translation() = s * M;
  RenderOptions o = preset(Realism::kLab, 1);
  o.bodies = {box(X_BC * X_CS, Eigen::Vector3d(2 * half_x, 2 * half_y, 0.002))};
  const Rendering hidden = render(scene, o);
  // Expected: the fraction of the axis whose ray meets the plate's plane inside it.
  const int n = 20000;
  int behind = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d p = rod.A_C + ((k + 0.5) / n) * (rod.B_C - rod.A_C);
    const Eigen::Vector3d q = p * (s * M.dot(m) / p.dot(m));  // on the plate's plane
    const Eigen::Vector3d r = q - s * M;
    behind += std::abs(r.dot(e_x)) <= half_x && std::abs(r.dot(e_y)) <= half_y;
  }
  const double expected = 1.0 - static_cast<double>(behind) / n;
  INFO("expected visible fraction " << expected);
  REQUIRE(expected > 0.2);
  REQUIRE(expected < 0.8);
  CHECK(hidden.rods[k_rod].visible_fraction == Approx(expected).margin(0.015));
  // Plain draws no bodies: the plain truth is unchanged by them.
  o.realism = Realism::kPlain;
  CHECK(render(scene, o).rods[k_rod].visible_fraction == 1.0);
}

TEST_CASE("realism: a box above the board casts its shadow where the light projects it") {
  const Scene scene = i4_scene(kOffCentre);
  RenderOptions o = preset(Realism::kLab, 5);
  const Rendering bare = render(scene, o);
  REQUIRE(bare.light_C.norm() == Approx(1.0));
  // An 8 x 8 cm plate 20 cm above the board's centre (the printed face is up, toward -z_T).
  const Eigen::Isometry3d X_BC = scene.setup.X_CB.inverse();
  const Eigen::Vector2d centre_T = scene.board.top_left_T() + 0.5 * scene.board.size();
  const Eigen::Vector3d up_C = -bare.X_CT.linear().col(2);
  const Eigen::Vector3d P_C =
      bare.X_CT * Eigen::Vector3d(centre_T.x(), centre_T.y(), 0.0) + 0.2 * up_C;
  Eigen::Isometry3d X_CS = frame_along(P_C, up_C);
  const Eigen::Vector3d size(0.08, 0.08, 0.004);
  o.bodies = {box(X_BC * X_CS, size)};
  const Rendering shaded = render(scene, o);

  // The shadow: the box's corners projected along the light onto the board's plane, in T.
  const Eigen::Isometry3d X_TC = bare.X_CT.inverse();
  const Eigen::Vector3d L_T = X_TC.linear() * bare.light_C;
  std::vector<cv::Point2f> shadow, image_of_box;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c_S(((k & 1) ? 0.5 : -0.5) * size.x(), ((k & 2) ? 0.5 : -0.5) * size.y(),
                              ((k & 4) ? 0.5 : -0.5) * size.z());
    const Eigen::Vector3d c_C = X_CS * c_S, c_T = X_TC * c_C;
    const Eigen::Vector3d on_board = c_T - (c_T.z() / L_T.z()) * L_T;
    shadow.emplace_back(static_cast<float>(on_board.x()), static_cast<float>(on_board.y()));
    const auto px = scene.camera.project(c_C);
    REQUIRE(px);
    image_of_box.emplace_back(static_cast<float>(px->x()), static_cast<float>(px->y()));
  }
  std::vector<cv::Point2f> shadow_hull, box_hull;
  cv::convexHull(shadow, shadow_hull);
  cv::convexHull(image_of_box, box_hull);
  const Eigen::Vector2d lo = scene.board.top_left_T(), hi = lo + scene.board.size();
  double in_sum = 0, out_sum = 0;
  int in_n = 0, out_n = 0;
  for (int y = 0; y < scene.camera.height; ++y)
    for (int x = 0; x < scene.camera.width; ++x) {
      if (cv::pointPolygonTest(box_hull, cv::Point2f(x, y), true) > -3.0)
        continue;  // the box itself
      const Eigen::Vector2d nrm = scene.camera.normalised(Eigen::Vector2d(x, y));
      const Eigen::Vector3d d_T = X_TC.linear() * Eigen::Vector3d(nrm.x(), nrm.y(), 1.0);
      const Eigen::Vector3d o_T = X_TC.translation();
      const Eigen::Vector3d p_T = o_T - (o_T.z() / d_T.z()) * d_T;
      if (p_T.x() < lo.x() + 0.01 || p_T.y() < lo.y() + 0.01 || p_T.x() > hi.x() - 0.01 ||
          p_T.y() > hi.y() - 0.01)
        continue;
      const double inside = cv::pointPolygonTest(
          shadow_hull, cv::Point2f(static_cast<float>(p_T.x()), static_cast<float>(p_T.y())), true);
      // The board's own pattern cancels in the difference with the unshadowed image.
      const double diff = bare.image.at<std::uint8_t>(y, x) - shaded.image.at<std::uint8_t>(y, x);
      if (inside > 0.005) in_sum += diff, ++in_n;
      if (inside < -0.01) out_sum += std::abs(diff), ++out_n;
    }
  INFO("light_T " << L_T.transpose() << ", " << in_n << " px in the shadow, " << out_n
                  << " outside");
  REQUIRE(in_n > 200);
  REQUIRE(out_n > 2000);
  CHECK(in_sum / in_n > 20.0);   // darker in the shadow: the direct light is gone
  CHECK(out_sum / out_n < 2.0);  // the same elsewhere (noise and JPEG alike: same seed)
}

TEST_CASE("realism: the same seed gives the same image, another seed another one") {
  const Scene scene = i4_scene(kOffCentre);
  for (const Realism r : {Realism::kLab, Realism::kWorkshop}) {
    INFO(realism_name(r));
    const cv::Mat a = render(scene, preset(r, 11)).image, b = render(scene, preset(r, 11)).image;
    const cv::Mat c = render(scene, preset(r, 12)).image;
    CHECK(cv::norm(a, b, cv::NORM_INF) == 0.0);
    CHECK(cv::norm(a, c, cv::NORM_L1) / a.total() > 5.0);  // other light, clutter and noise
  }
}

TEST_CASE("realism: workshop's JPEG output decodes and differs a little from the unencoded one") {
  const Scene scene = i4_scene(kOffCentre);
  RenderOptions o = preset(Realism::kWorkshop, 3);
  const cv::Mat jpeg = render(scene, o).image;
  o.jpeg = false;
  const cv::Mat raw = render(scene, o).image;
  REQUIRE(jpeg.type() == CV_8UC1);
  REQUIRE(jpeg.size() == raw.size());
  const double mean_abs = cv::norm(jpeg, raw, cv::NORM_L1) / raw.total();
  CHECK(mean_abs > 0.3);
  CHECK(mean_abs < 6.0);
}

TEST_CASE("realism: names parse, others are refused") {
  CHECK(parse_realism("plain") == Realism::kPlain);
  CHECK(parse_realism("lab") == Realism::kLab);
  CHECK(parse_realism("workshop") == Realism::kWorkshop);
  CHECK_THROWS_AS(parse_realism("photo"), InputError);
  CHECK(std::string(realism_name(Realism::kWorkshop)) == "workshop");
}

TEST_CASE("realism in scene files: render.realism, the package's bodies, render.bodies: none") {
  const SceneFile plain = parse_scene(YAML::Load("mechanism: i4\n"), "s.yaml");
  CHECK(plain.render.realism == Realism::kPlain);
  CHECK(plain.render.bodies.size() == 10);  // mechanisms/i4/bodies.yaml
  const SceneFile w = parse_scene(YAML::Load("mechanism: i4\nrender: {realism: workshop, bodies: none}\n"),
                                  "s.yaml");
  CHECK(w.render.realism == Realism::kWorkshop);
  CHECK(w.render.bodies.empty());
  CHECK_THROWS_WITH(parse_scene(YAML::Load("mechanism: i4\nrender: {realism: photo}\n"), "s.yaml"),
                    Catch::Contains("render.realism") && Catch::Contains("photo"));
}
