// The synthetic camera: its ground truth against independent computations, the
// image against that truth (rod limbs, board corners found by OpenCV), noise,
// errors, scene files and `pmcal render`.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "builtin_kernels.hpp"
#include "cli_helpers.hpp"
#include "i4_render_scene.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using namespace pmcal;
using testing::i4_model;
using testing::i4_scene;

namespace {

RenderOptions clean(int supersampling = 4) {
  RenderOptions o;
  o.supersampling = supersampling;
  return o;
}

const Eigen::Vector4d kCentre(0.75, 0.0, -0.6, 0.0);
const Eigen::Vector4d kOffCentre(0.85, 0.08, -0.5, 0.03);

/// Bilinear sample of an 8-bit image.
double sample(const cv::Mat& img, const Eigen::Vector2d& p) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y()));
  const double fx = p.x() - x0, fy = p.y() - y0;
  const auto at = [&](int y, int x) { return static_cast<double>(img.at<std::uint8_t>(y, x)); };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
         fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

/// A limb plane h (normalised image line) as a pixel-space line l . (u, v, 1) = 0, |l_01| = 1.
Eigen::Vector3d pixel_line(const CameraModel& camera, const Eigen::Vector3d& h) {
  const Eigen::Vector3d l = camera.K.inverse().transpose() * h;
  return l / l.head<2>().norm();
}

}  // namespace

TEST_CASE("render truth: limb planes, lines and board pose agree with independent geometry") {
  for (const Eigen::Vector4d& X : {kCentre, kOffCentre}) {
    const Scene scene = i4_scene(X);
    const Rendering r = render(scene, clean(1));
    const Eigen::VectorXd pose = i4_model().dkm(scene.xi, scene.q);
    const std::vector<Rod> rods = i4_model().legs(scene.xi, pose);
    REQUIRE(r.rods.size() == rods.size());
    for (std::size_t k = 0; k < rods.size(); ++k) {
      const RodTruth& t = r.rods[k];
      const Eigen::Vector3d A = scene.setup.X_CB * rods[k].A, B = scene.setup.X_CB * rods[k].B;
      CHECK((t.A_C - A).norm() < 1e-12);
      CHECK((t.B_C - B).norm() < 1e-12);
      CHECK(t.radius == rods[k].radius);
      CHECK((t.u_C - (B - A).normalized()).norm() < 1e-12);
      CHECK((t.m_C - B.cross(t.u_C)).norm() < 1e-12);  // any point of the line
      for (const Eigen::Vector3d& h : {t.h1_C, t.h2_C}) {
        CHECK(std::abs(h.norm() - 1.0) < 1e-12);
        CHECK(std::abs(h.dot(t.u_C)) < 1e-12);  // contains the axis direction
        // Tangent: every axis point at distance r from the plane through C.
        CHECK(std::abs(std::abs(h.dot(A)) - t.radius) < 1e-12);
        CHECK(std::abs(std::abs(h.dot(B)) - t.radius) < 1e-12);
      }
      CHECK((t.h1_C - t.h2_C).norm() > 1e-6);                            // two distinct planes
      CHECK((t.h1_C.cross(t.h2_C).normalized() - t.u_C).norm() < 1e-9);  // eq. 7
      CHECK(t.visible_fraction > 0.5);
    }
    const Eigen::Isometry3d X_CT =
        scene.setup.X_CB * i4_model().end_effector(scene.xi, pose) * scene.setup.X_ET;
    CHECK((r.X_CT.matrix() - X_CT.matrix()).norm() < 1e-12);
    const std::vector<Eigen::Vector3d> corners = scene.board.corners();
    REQUIRE(r.corner_pixels.size() == corners.size());
    for (std::size_t k = 0; k < corners.size(); ++k) {
      const Eigen::Vector3d p = scene.camera.K * (X_CT * corners[k]);  // no distortion
      CHECK((r.corner_pixels[k] - p.hnormalized()).norm() < 1e-9);
    }
  }
}

TEST_CASE("built-in scenes see every rod and the whole board over the workspace") {
  for (const auto& model : pmcal::testing::builtin_models()) {
    const SceneFile file = default_scene(model->name());
    Scene scene;
    scene.model = model.get();
    scene.xi = model->nominal().values();
    scene.setup.X_CB = file.X_BC.inverse();
    scene.setup.X_ET = file.X_ET;
    scene.camera = file.camera;
    scene.board = file.board;
    std::mt19937_64 rng(5);
    for (const Eigen::VectorXd& X : sample_workspace(*model, model->nominal(), 8, rng)) {
      scene.q = model->ikm(scene.xi, X);
      const Rendering r = render(scene, clean(1));
      INFO(model->name() << " at X = " << X.transpose());
      // The board may hide up to two thirds of a gough leg (docs/rendering.md).
      for (const RodTruth& rod : r.rods) CHECK(rod.visible_fraction > (model->name() == "gough" ? 0.3 : 0.5));
      for (const Eigen::Vector2d& c : r.corner_pixels)
        CHECK((c.x() > 10 && c.y() > 10 && c.x() < 1014 && c.y() < 758));
      // Squares of at least 12 px.
      CHECK((r.corner_pixels[1] - r.corner_pixels[0]).norm() > 12.0);
    }
  }
}

TEST_CASE("render: rods are bright where their axes project, background far from everything") {
  const Scene scene = i4_scene(kOffCentre);
  const Rendering r = render(scene, clean(2));
  REQUIRE(r.image.type() == CV_8UC1);
  REQUIRE(r.image.cols == 1024);
  REQUIRE(r.image.rows == 768);
  for (const RodTruth& rod : r.rods) {
    if (rod.visible_fraction < 1.0) continue;  // the midpoint may be hidden
    const auto mid = scene.camera.project((rod.A_C + rod.B_C) / 2);
    REQUIRE(mid);
    CHECK(sample(r.image, *mid) > 190.0);
  }
  // Far from every projected rod and from the board: the background, within its texture.
  int background_pixels = 0;
  for (int y = 4; y < r.image.rows; y += 37)
    for (int x = 4; x < r.image.cols; x += 41) {
      const Eigen::Vector2d p(x, y);
      bool far = true;
      for (const RodTruth& rod : r.rods) {
        const Eigen::Vector2d a = *scene.camera.project(rod.A_C),
                              b = *scene.camera.project(rod.B_C);
        const double s = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
        far = far && (a + s * (b - a) - p).norm() > 20.0;
      }
      for (const Eigen::Vector2d& c : r.corner_pixels) far = far && (c - p).norm() > 120.0;
      if (!far) continue;
      ++background_pixels;
      CHECK(std::abs(r.image.at<std::uint8_t>(y, x) - 70) <= 7);
    }
  CHECK(background_pixels > 300);
}

TEST_CASE("render: rod edges lie on the true limb lines (eq. 6)") {
  const Scene scene = i4_scene(kOffCentre);
  const Rendering r = render(scene, clean(8));
  int edges = 0;
  double worst = 0.0;
  for (const RodTruth& rod : r.rods) {
    for (const double s : {0.2, 0.4}) {  // the board hides the platform ends
      const Eigen::Vector2d c = *scene.camera.project(rod.A_C + s * (rod.B_C - rod.A_C));
      if (sample(r.image, c) < 190.0) continue;  // hidden there
      for (const Eigen::Vector3d& h : {rod.h1_C, rod.h2_C}) {
        const Eigen::Vector3d l = pixel_line(scene.camera, h);
        // Walk from the axis across the limb along the line normal, outward.
        Eigen::Vector2d n = l.head<2>();
        const double d_axis = l.dot(c.homogeneous());
        if (d_axis > 0) n = -n;  // n points from the axis toward the line and beyond
        const double outside = sample(r.image, c + (std::abs(d_axis) + 4.0) * n);
        const double inside = sample(r.image, c);
        const double level = (outside + inside) / 2;
        double crossing = NAN;
        for (double t = 0.0; t < std::abs(d_axis) + 4.0; t += 0.01)
          if (sample(r.image, c + t * n) < level) {
            crossing = t;
            break;
          }
        REQUIRE(std::isfinite(crossing));
        INFO("rod " << rod.rod << " at " << s << ": edge " << crossing << " px from the axis, limb "
                    << std::abs(d_axis));
        CHECK(std::abs(crossing - std::abs(d_axis)) < 0.3);
        worst = std::max(worst, std::abs(crossing - std::abs(d_axis)));
        ++edges;
      }
    }
  }
  WARN("rod edges: worst distance to the limb line " << worst << " px over " << edges);
  CHECK(edges >= 24);
}

TEST_CASE("render: board corners found by OpenCV are at the true corner pixels") {
  for (const bool distorted : {false, true})
    for (const Eigen::Vector4d& X : {kCentre, kOffCentre}) {
      Scene scene = i4_scene(X);
      // Barrel distortion: rays through normalised() must agree with project() (the truth).
      // The camera turned by 20 degrees, so that the board is off-axis, where it moves by ~9 px.
      if (distorted) {
        scene.camera.distortion = Eigen::Vector4d(-0.25, 0.08, 0.001, -0.001);
        scene.setup.X_CB.prerotate(Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitY()));
      }
      const Rendering r = render(scene, clean(4));
      if (distorted) {  // the lens matters here: far from the pinhole pixels
        const Eigen::Vector3d p = scene.camera.K * (r.X_CT * scene.board.corners()[0]);
        CHECK((p.hnormalized() - r.corner_pixels[0]).norm() > 3.0);
      }
      std::vector<cv::Point2f> found;
      const cv::Size pattern(scene.board.cols, scene.board.rows);
      REQUIRE(cv::findChessboardCorners(
          r.image, pattern, found, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE));
      cv::cornerSubPix(r.image, found, cv::Size(4, 4), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
      REQUIRE(found.size() == r.corner_pixels.size());
      double sum = 0.0;
      for (const cv::Point2f& f : found) {
        double best = 1e9;
        for (const Eigen::Vector2d& c : r.corner_pixels)
          best = std::min(best, (c - Eigen::Vector2d(f.x, f.y)).norm());
        sum += best * best;
      }
      const double rms = std::sqrt(sum / found.size());
      WARN("board corners" << (distorted ? " (distorted)" : "") << ": RMS " << rms
                           << " px against findChessboardCorners");
      CHECK(rms < 0.15);
    }
}

TEST_CASE("render_board: a board alone, found at the exact projection of its corners") {
  CameraModel camera = paper_camera();
  camera.distortion = Eigen::Vector4d(-0.25, 0.08, 0.001, -0.001);
  const BoardSpec board = parse_board_spec("chessboard:9x6:0.03");
  cv::Mat K(3, 3, CV_64F), D(1, 4, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = camera.K(r, c);
  for (int i = 0; i < 4; ++i) D.at<double>(i) = camera.distortion[i];
  // Tilted 35 degrees and off-axis, where the lens moves the corners by several pixels.
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.0, 0.0, 0.5), Eigen::Vector3d(0.1, -0.08, 0.55)}) {
    Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
    X_CT.linear() = (Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 1, 0).normalized()) *
                     Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                        .toRotationMatrix();
    X_CT.translation() = p - X_CT.linear() * Eigen::Vector3d(0.12, 0.075, 0.0);  // board centre
    const Rendering r = render_board(camera, board, X_CT, clean(2));
    REQUIRE(r.image.size() == cv::Size(camera.width, camera.height));
    CHECK(r.rods.empty());
    CHECK(r.X_CT.isApprox(X_CT));
    // The truth against OpenCV's projection.
    std::vector<cv::Point3d> object;
    for (const Eigen::Vector3d& p_T : board.corners()) object.emplace_back(p_T.x(), p_T.y(), 0.0);
    const Eigen::AngleAxisd aa(X_CT.linear());
    const Eigen::Vector3d rvec = aa.angle() * aa.axis(), tvec = X_CT.translation();
    std::vector<cv::Point2d> expected;
    cv::projectPoints(object, cv::Vec3d(rvec.x(), rvec.y(), rvec.z()),
                      cv::Vec3d(tvec.x(), tvec.y(), tvec.z()), K, D, expected);
    REQUIRE(r.corner_pixels.size() == expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i)
      CHECK((r.corner_pixels[i] - Eigen::Vector2d(expected[i].x, expected[i].y)).norm() < 1e-9);
    const Eigen::Vector3d pinhole = camera.K * (X_CT * board.corners()[0]);
    CHECK((pinhole.hnormalized() - r.corner_pixels[0]).norm() > 2.0);  // the lens matters
    // The image against the truth.
    const auto det = detect_board(r.image, board, 30.0);
    REQUIRE(det);
    REQUIRE(det->ids.size() == expected.size());
    double sum = 0.0;
    for (std::size_t i = 0; i < det->ids.size(); ++i)
      sum +=
          (det->pixels[i] - r.corner_pixels[static_cast<std::size_t>(det->ids[i])]).squaredNorm();
    const double rms = std::sqrt(sum / det->ids.size());
    WARN("render_board: detected corners RMS " << rms << " px from the truth");
    CHECK(rms < 0.1);
  }
  // Seen from behind: a plain plate, no corners to find.
  Eigen::Isometry3d X_back = Eigen::Isometry3d::Identity();
  X_back.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_back.translation() = Eigen::Vector3d(0.12, -0.075, 0.5);
  CHECK_FALSE(detect_board(render_board(camera, board, X_back, clean(2)).image, board, 30.0));
  RenderOptions bad = clean(0);
  CHECK_THROWS_AS(render_board(camera, board, X_back, bad), InputError);
}

TEST_CASE("render: the same seed gives the same image, and noise has the requested deviation") {
  const Scene scene = i4_scene(kCentre);
  RenderOptions noisy = clean(1);
  noisy.noise_sd = 3.0;
  noisy.seed = 11;
  const Rendering a = render(scene, noisy), b = render(scene, noisy);
  CHECK(cv::countNonZero(a.image != b.image) == 0);
  RenderOptions other = noisy;
  other.seed = 12;
  CHECK(cv::countNonZero(render(scene, other).image != a.image) > 100000);

  RenderOptions quiet = noisy;
  quiet.noise_sd = 0.0;
  const Rendering c = render(scene, quiet);
  // A corner region with neither rods nor board (checked on the noise-free image: flat texture).
  const cv::Rect region(0, 0, 160, 120);
  double lo, hi;
  cv::minMaxLoc(c.image(region), &lo, &hi);
  REQUIRE(hi - lo <= 12);
  cv::Mat diff;
  cv::subtract(a.image(region), c.image(region), diff, cv::noArray(), CV_64F);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  // 19200 samples: the deviation's own sd is about 3 / sqrt(2 * 19200) = 0.015; 8-bit
  // rounding of both images adds about 1/6 grey level squared.
  CHECK(std::abs(mean[0]) < 0.1);
  CHECK(std::abs(sd[0] - std::sqrt(9.0 + 1.0 / 6)) < 0.08);
}

TEST_CASE("render: blur spreads a rod edge") {
  const Scene scene = i4_scene(kCentre);
  RenderOptions blurred = clean(2);
  blurred.blur_sigma_px = 2.0;
  const cv::Mat sharp = render(scene, clean(2)).image, soft = render(scene, blurred).image;
  cv::Mat gs, gb;
  cv::Sobel(sharp, gs, CV_32F, 1, 0);
  cv::Sobel(soft, gb, CV_32F, 1, 0);
  double ms, mb;
  cv::minMaxLoc(cv::abs(gs), nullptr, &ms);
  cv::minMaxLoc(cv::abs(gb), nullptr, &mb);
  CHECK(mb < 0.6 * ms);
}

TEST_CASE("render: configurations outside the workspace throw WorkspaceError") {
  Scene scene = i4_scene(kCentre);
  scene.q[1] += 2.0;  // leg 1 cannot reach: no assembly
  CHECK_THROWS_AS(render(scene, clean(1)), WorkspaceError);
}

TEST_CASE("scene files: fields, poses, joints and defaults") {
  const fs::path dir = testing::scratch_dir("render_scene");
  testing::write_file(dir, "joints.csv", "q1,q2,q3,q4\n-0.1,-0.2,-0.3,-0.4\n0.1,0.2,0.3,0.4\n");
  const fs::path file = testing::write_file(dir, "scene.yaml", R"(mechanism: i4
parameters: {L: 0.9949}
camera: paper
camera_pose: {position: [1, 2, 3], look_at: [1, 2, 4], up: [0, -1, 0]}
board: chessboard:6x4:0.04
board_pose: centred
render: {supersampling: 2, blur_sigma_px: 0.7, noise_sd: 1.5, seed: 9, background: 60}
joints: joints.csv
)");
  const SceneFile s = read_scene(file);
  CHECK(s.mechanism == "i4");
  REQUIRE(s.parameters.size() == 1);
  CHECK(s.parameters[0].first == "L");
  CHECK(s.parameters[0].second == 0.9949);
  CHECK(s.camera.width == 1024);
  CHECK((s.X_BC.translation() - Eigen::Vector3d(1, 2, 3)).norm() < 1e-15);
  // Looking along +z_B, image up along -y_B: x_C = x_B, y_C = y_B.
  CHECK((s.X_BC.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  CHECK(s.board.cols == 6);
  // centred: the board centre at E, z_T along the optical axis.
  const Eigen::Vector2d c = s.board.top_left_T() + s.board.size() / 2;
  CHECK((s.X_ET * Eigen::Vector3d(c.x(), c.y(), 0)).norm() < 1e-12);
  CHECK((s.X_ET.linear().col(2) - s.X_BC.linear().col(2)).norm() < 1e-12);
  CHECK(s.render.supersampling == 2);
  CHECK(s.render.blur_sigma_px == 0.7);
  CHECK(s.render.noise_sd == 1.5);
  CHECK(s.render.seed == 9);
  CHECK(s.render.background == 60);
  REQUIRE(s.joints.size() == 2);
  CHECK(s.joints[1][3] == 0.4);

  YAML::Node doc = YAML::Load(R"(mechanism: i4
camera_pose: {position: [0, 0, -2], rotation_vector: [0, 0, 0.5]}
board_pose: {position: [0, 0, -0.1], rotation_vector: [0.1, 0, 0]}
joints: [[1, 2, 3, 4]]
)");
  const SceneFile t = parse_scene(doc, "inline.yaml");
  CHECK((t.X_BC.linear() - Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix())
            .norm() < 1e-12);
  CHECK((t.X_ET.translation() - Eigen::Vector3d(0, 0, -0.1)).norm() < 1e-15);
  CHECK(t.board.text() == default_scene("i4").board.text());  // not given: the built-in one
  CHECK(t.joints.size() == 1);

  CHECK_THROWS_AS(default_scene("no_such_robot"), InputError);
  fs::remove_all(dir);
}

TEST_CASE("scene files: every error names the file, the line and the field") {
  const fs::path dir = testing::scratch_dir("render_bad_scene");
  const auto expect = [&](const std::string& body, const std::string& where,
                          const std::string& what) {
    const fs::path file = testing::write_file(dir, "bad.yaml", body);
    try {
      read_scene(file);
      FAIL("no error for:\n" << body);
    } catch (const InputError& e) {
      const std::string msg = e.what();
      INFO(msg);
      CHECK(msg.find(file.string() + ":" + where) != std::string::npos);
      CHECK(msg.find(what) != std::string::npos);
    }
  };
  expect("mechanism: i4\ncolour: red\n", "2", "unknown field 'colour'");
  expect("mechanism: i4\nrender: {supersampling: many}\n", "2", "render.supersampling");
  expect("mechanism: i4\nrender:\n  noise_sd: -1\n", "3", "render.noise_sd");
  expect("mechanism: i4\nrender:\n  gamma: 2\n", "3", "render.gamma");
  expect("mechanism: i4\ncamera_pose: {position: [1, 2], rotation_vector: [0, 0, 0]}\n", "2",
         "camera_pose.position");
  expect("mechanism: i4\ncamera_pose:\n  position: [1, 2, .nan]\n  rotation_vector: [0, 0, 0]\n",
         "3", "camera_pose.position[2]");
  expect("mechanism: i4\ncamera_pose: {position: [0, 0, 0], look_at: [0, 0, 1], up: [0, 0, 1]}\n",
         "2", "up");
  expect("mechanism: i4\nboard: chessboard:0x5:0.03\n", "2", "board");
  expect("mechanism: i4\nboard_pose: sideways\n", "2", "board_pose");
  expect("mechanism: i4\njoints:\n  - [1, 2, 3, 4]\n  - [1, 2, 3]\n", "4", "joints[1]");
  expect("mechanism: i4\njoints: missing.csv\n", "2", "joints");
  expect("mechanism: i4\ncamera: nowhere.yaml\n", "2", "camera");
  expect("mechanism: robot_without_scene\n", "", "missing field 'camera_pose'");
  fs::remove_all(dir);
}

TEST_CASE("pmcal render writes images, joints and truth, and nothing for a bad scene") {
  const fs::path dir = testing::scratch_dir("render_cli");
  testing::write_file(dir, "scene.yaml", R"(mechanism: i4
render: {supersampling: 1, noise_sd: 1, seed: 3}
joints:
  - [-0.0525, 0.1293, -0.0525, 0.1317]
  - [-0.1, 0.1, -0.05, 0.15]
)");
  const testing::Run run = testing::run_pmcal_in(
      dir, fmt::format("render '{}' -o '{}' --overlay-truth", (dir / "scene.yaml").string(),
                       (dir / "out").string()));
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  for (const char* name : {"0.png", "1.png", "0_truth.png", "joints.csv", "truth.csv"})
    CHECK(fs::is_regular_file(dir / "out" / name));
  const cv::Mat image = cv::imread((dir / "out" / "1.png").string(), cv::IMREAD_UNCHANGED);
  CHECK(image.type() == CV_8UC1);
  CHECK(image.cols == 1024);
  const std::string truth = read_text_file(dir / "out" / "truth.csv");
  CHECK(truth.find("1.png,board,") != std::string::npos);
  CHECK(truth.find("1.png,rod,7,") != std::string::npos);

  testing::write_file(dir, "bad.yaml", "mechanism: i4\njoints:\n  - [0, 5, 0, 0]\n");
  const testing::Run bad = testing::run_pmcal_in(
      dir, fmt::format("render '{}' -o '{}'", (dir / "bad.yaml").string(), (dir / "bad").string()));
  CHECK(bad.exit_code == 1);
  CHECK(bad.err.find("configuration 0") != std::string::npos);
  CHECK(!fs::exists(dir / "bad"));
  fs::remove_all(dir);
}

TEST_CASE("render: a rod seen end-on has no limb lines; a camera inside a rod is refused") {
  const gough::GoughModel gough;
  const SceneFile file = default_scene("gough");
  Scene scene;
  scene.model = &gough;
  scene.xi = gough.nominal().values();
  const Eigen::VectorXd X = (gough.workspace_box().lower + gough.workspace_box().upper) / 2;
  scene.q = gough.ikm(scene.xi, X);
  scene.setup.X_ET = file.X_ET;
  scene.camera = file.camera;
  scene.board = file.board;
  const Rod leg = gough.legs(scene.xi, X)[0];
  const Eigen::Vector3d u = (leg.B - leg.A).normalized();
  // On the axis line of leg 1, 0.5 m beyond its platform joint, looking back along it.
  const Eigen::Vector3d p_BC = leg.B + 0.5 * u;
  scene.setup.X_CB = look_at_pose(p_BC, leg.A, Eigen::Vector3d::UnitX(), "test").inverse();
  const Rendering r = render(scene, clean(1));
  CHECK(r.rods[0].h1_C.array().isNaN().all());
  CHECK(r.rods[0].h2_C.array().isNaN().all());
  for (std::size_t k = 1; k < r.rods.size(); ++k) CHECK(r.rods[k].h1_C.allFinite());
  // Halfway along the same rod: inside it.
  scene.setup.X_CB = look_at_pose((leg.A + leg.B) / 2, leg.A, Eigen::Vector3d::UnitX(), "test").inverse();
  CHECK_THROWS_WITH(render(scene, clean(1)), Catch::Contains("inside a rod"));
}
