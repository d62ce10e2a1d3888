// The camera model against OpenCV, its intrinsics file, board specs and images, board
// detection in exactly rendered views and in the renderer's (render_board), and
// `pmcal camera calibrate` on the renderer's views.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "cli_helpers.hpp"
#include "i4_kernel.hpp"
#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/vision/camera_calibration.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using namespace pmcal;

namespace {

/// Detection time budget in the tests: generous, so that results do not depend on the
/// machine's load (speed is measured in bench/).
constexpr double kBudget = 30.0;

/// A camera with a 640 x 480 sensor and OpenCV's distortion coefficients `d`.
CameraModel test_camera(const std::vector<double>& d = {}) {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.K << 520.0, 0.0, 322.5, 0.0, 518.0, 236.25, 0.0, 0.0, 1.0;
  c.distortion = Eigen::Map<const Eigen::VectorXd>(d.data(), static_cast<Eigen::Index>(d.size()));
  return c;
}

const std::vector<std::vector<double>> kDistortions = {
    {-0.28, 0.09, 0.001, -0.0007},
    {-0.28, 0.09, 0.001, -0.0007, -0.01},
    {0.1, -0.05, 0.002, 0.001, 0.01, 0.05, -0.02, 0.01},
    {0.1, -0.05, 0.002, 0.001, 0.01, 0.05, -0.02, 0.01, 0.001, -0.002, 0.0015, 0.0005},
    {-0.2, 0.05, 0.001, 0.001, 0.0, 0.0, 0.0, 0.0, 0.001, 0.0, -0.001, 0.0, 0.01, -0.02}};

/// X_CT looking at the board's centre from `distance`, tilted by `tilt_x`, `tilt_y` and
/// turned by `roll` about the optical axis (rad).
Eigen::Isometry3d board_pose(const BoardSpec& spec, double distance, double tilt_x, double tilt_y,
                             double roll, Eigen::Vector2d shift_C = {0, 0}) {
  const Eigen::Vector3d centre_T(0.5 * (spec.corners().back().x()),
                                 0.5 * (spec.corners().back().y()), 0.0);
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear() = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  X_CT.translation() =
      Eigen::Vector3d(shift_C.x(), shift_C.y(), distance) - X_CT.linear() * centre_T;
  return X_CT;
}

/// An exact rendering of the board at X_CT: each of ss x ss samples per pixel casts the
/// ray of CameraModel::normalised() onto the board plane (lens distortion included), and
/// reads the board image there; the background is a smooth grey ramp.
cv::Mat render_view(const CameraModel& camera, const BoardSpec& spec, const Eigen::Isometry3d& X_CT,
                    int ss = 3) {
  const double ppm = 2.0 * camera.K(0, 0) / 0.3;  // fine enough for boards 0.3 m away and up
  const cv::Mat board = board_image(spec, ppm);
  cv::Mat board_f;
  board.convertTo(board_f, CV_32F);
  const Eigen::Vector2d tl = spec.top_left_T();
  const Eigen::Matrix3d R_TC = X_CT.linear().transpose();
  const Eigen::Vector3d p_TC = -R_TC * X_CT.translation();
  cv::Mat out(camera.height, camera.width, CV_8U);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      double sum = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          const Eigen::Vector2d px(u - 0.5 + (i + 0.5) / ss, v - 0.5 + (j + 0.5) / ss);
          const Eigen::Vector2d x = camera.normalised(px);
          const Eigen::Vector3d d_T = R_TC * Eigen::Vector3d(x.x(), x.y(), 1.0);
          const double lambda = -p_TC.z() / d_T.z();
          double g = 60.0 + 60.0 * u / camera.width + 20.0 * v / camera.height;
          if (lambda > 0) {
            const Eigen::Vector3d p_T = p_TC + lambda * d_T;
            const double bx = (p_T.x() - tl.x()) * ppm - 0.5, by = (p_T.y() - tl.y()) * ppm - 0.5;
            if (bx >= 0 && by >= 0 && bx < board.cols - 1 && by < board.rows - 1) {
              const int x0 = static_cast<int>(bx), y0 = static_cast<int>(by);
              const double fx = bx - x0, fy = by - y0;
              g = (1 - fy) *
                      ((1 - fx) * board_f.at<float>(y0, x0) + fx * board_f.at<float>(y0, x0 + 1)) +
                  fy * ((1 - fx) * board_f.at<float>(y0 + 1, x0) +
                        fx * board_f.at<float>(y0 + 1, x0 + 1));
              g = 25.0 + g * (215.0 / 255.0);  // print contrast
            }
          }
          sum += g;
        }
      out.at<unsigned char>(v, u) = cv::saturate_cast<unsigned char>(sum / (ss * ss));
    }
  return out;
}

/// True pixels of the board's corners at X_CT.
std::vector<Eigen::Vector2d> true_corners(const CameraModel& camera, const BoardSpec& spec,
                                          const Eigen::Isometry3d& X_CT) {
  std::vector<Eigen::Vector2d> px;
  for (const Eigen::Vector3d& p_T : spec.corners()) px.push_back(*camera.project(X_CT * p_T));
  return px;
}

/// RMS distance between detected and true corners, matched by id.
double rms_error(const BoardDetection& det, const std::vector<Eigen::Vector2d>& truth) {
  double sum = 0;
  for (size_t i = 0; i < det.ids.size(); ++i)
    sum += (det.pixels[i] - truth[static_cast<size_t>(det.ids[i])]).squaredNorm();
  return std::sqrt(sum / static_cast<double>(det.ids.size()));
}

}  // namespace

TEST_CASE("project agrees with cv::projectPoints for every distortion model") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (const auto& d : kDistortions) {
    const CameraModel camera = test_camera(d);
    std::vector<cv::Point3d> points;
    for (int i = 0; i < 50; ++i)
      points.emplace_back(0.5 * uni(rng), 0.4 * uni(rng), 1.0 + 0.5 * uni(rng));
    cv::Mat K(3, 3, CV_64F), D(1, static_cast<int>(d.size()), CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = camera.K(r, c);
    for (size_t i = 0; i < d.size(); ++i) D.at<double>(static_cast<int>(i)) = d[i];
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, expected);
    for (size_t i = 0; i < points.size(); ++i) {
      const auto px = camera.project({points[i].x, points[i].y, points[i].z});
      REQUIRE(px);
      CHECK(std::abs(px->x() - expected[i].x) < 1e-9);
      CHECK(std::abs(px->y() - expected[i].y) < 1e-9);
    }
  }
  CHECK_FALSE(test_camera().project({0.1, 0.1, -1.0}));
  CHECK_FALSE(test_camera().project({0.1, 0.1, 0.0}));
}

TEST_CASE("normalised inverts pixel, distortion included") {
  for (const auto& d : kDistortions) {
    const CameraModel camera = test_camera(d);
    for (int v = 0; v <= camera.height; v += 48)
      for (int u = 0; u <= camera.width; u += 64) {
        const Eigen::Vector2d px(u, v);
        const Eigen::Vector2d x = camera.normalised(px);
        CHECK((camera.pixel(x) - px).norm() < 1e-9);
        CHECK((camera.normalised(camera.pixel(x)) - x).norm() < 1e-11);
      }
  }
  const CameraModel paper = paper_camera();
  CHECK(paper.width == 1024);
  CHECK(paper.height == 768);
  CHECK(paper.K(0, 0) == Approx(774.193548).epsilon(1e-8));
  CHECK(paper.K(1, 1) == paper.K(0, 0));
  CHECK(paper.K(0, 2) == 511.5);
  CHECK(paper.K(1, 2) == 383.5);
  CHECK((paper.normalised(*paper.project({0.1, -0.2, 1.3})) - Eigen::Vector2d(0.1, -0.2) / 1.3)
            .norm() < 1e-15);
}

TEST_CASE("the intrinsics file round-trips and its errors name the field") {
  const fs::path dir = testing::scratch_dir("camera_yaml");
  CameraModel camera = test_camera(kDistortions[1]);
  camera.K(0, 1) = 0.25;
  CameraCalibrationStats stats;
  stats.rms_px = 0.125;
  stats.per_view_rms_px = {0.1, 0.15};
  stats.views = {"a.png", "b.png"};
  stats.intrinsics_sd = Eigen::VectorXd::LinSpaced(9, 0.1, 0.9);
  stats.board = "chessboard:9x6:0.025";
  stats.board_points_T = {{0, 0, 0}, {0.025, 0, 0.001}};
  write_camera(dir / "cam.yaml", camera, &stats);
  const CameraModel read = read_camera(dir / "cam.yaml");
  CHECK(read.width == 640);
  CHECK(read.height == 480);
  CHECK(read.K == camera.K);
  CHECK(read.distortion == camera.distortion);
  const std::string text = read_text_file(dir / "cam.yaml");
  for (const char* field : {"avg_reprojection_error", "per_view_reprojection_errors",
                            "intrinsics_std_deviations", "view_names", "board_points"})
    CHECK(text.find(field) != std::string::npos);
  // Read back with OpenCV itself, as any OpenCV user would.
  cv::FileStorage fs((dir / "cam.yaml").string(), cv::FileStorage::READ);
  cv::Mat K;
  fs["camera_matrix"] >> K;
  CHECK(K.at<double>(0, 0) == 520.0);
  CHECK(static_cast<double>(fs["avg_reprojection_error"]) == 0.125);

  write_camera(dir / "plain.yaml", test_camera());
  CHECK(read_camera(dir / "plain.yaml").distortion.isZero(0.0));

  const auto expect_error = [&](const std::string& content, const std::string& words) {
    const fs::path file = testing::write_file(dir, "bad.yaml", content);
    CHECK_THROWS_WITH(read_camera(file), Catch::Contains("bad.yaml") && Catch::Contains(words));
  };
  const std::string good = read_text_file(dir / "plain.yaml");
  auto without = [&](const std::string& field) {
    std::string s = good;
    const size_t a = s.find(field);
    const size_t b = s.find('\n', s.find(']', a));
    s.erase(a, b - a + 1);
    return s;
  };
  expect_error(without("camera_matrix"), "camera_matrix");
  expect_error(without("distortion_coefficients"), "distortion_coefficients");
  std::string no_width = good;
  no_width.replace(no_width.find("image_width: 640"), 16, "image_width: -3");
  expect_error(no_width, "image_width");
  std::string bad_d = good;
  bad_d.replace(bad_d.find("cols: 5"), 7, "cols: 3");
  bad_d.replace(bad_d.find("data: [ 0., 0., 0., 0., 0. ]"), 28, "data: [ 0., 0., 0. ]");
  expect_error(bad_d, "distortion_coefficients");
  expect_error("%YAML:1.0\n---\nfoo: [1, 2\n", "bad.yaml");
  CHECK_THROWS_WITH(read_camera(dir / "missing.yaml"), Catch::Contains("missing.yaml"));
  fs::remove_all(dir);
}

TEST_CASE("board specs parse, print back and reject bad text") {
  const BoardSpec c = parse_board_spec("chessboard:9x6:0.025");
  CHECK(c.type == BoardSpec::Type::kChessboard);
  CHECK(c.cols == 9);
  CHECK(c.rows == 6);
  CHECK(c.square == 0.025);
  CHECK(c.text() == "chessboard:9x6:0.025");
  const BoardSpec a = parse_board_spec("charuco:5x7:0.04:0.03:DICT_5X5_100");
  CHECK(a.type == BoardSpec::Type::kCharuco);
  CHECK(a.marker == 0.03);
  CHECK(a.dictionary == "DICT_5X5_100");
  CHECK(parse_board_spec(a.text()).text() == a.text());
  CHECK(parse_board_spec("charuco:5x7:0.04:0.03").dictionary == "DICT_4X4_50");
  CHECK(parse_board_spec("charuco:5x7:0.04:0.03").text() == "charuco:5x7:0.04:0.03");
  for (const char* bad :
       {"", "chessboard", "chessboard:9x6", "chessboard:9x6:0", "chessboard:9x6:-1",
        "chessboard:9x6:abc", "chessboard:9:0.02", "chessboard:2x6:0.02", "chessboard:9x6:0.02:1",
        "chessboard:9x6:nan", "circles:9x6:0.02", "charuco:5x7:0.04", "charuco:5x7:0.04:0.05",
        "charuco:5x7:0.04:0.03:DICT_9X9", "charuco:20x20:0.04:0.03:DICT_4X4_50",
        "chessboard:-9x6:0.02", "chessboard:9x6x2:0.02"})
    CHECK_THROWS_AS(parse_board_spec(bad), InputError);
  CHECK_THROWS_WITH(parse_board_spec("chessboard:9x6:abc"), Catch::Contains("abc"));
}

TEST_CASE("board corners, size and image agree with each other and with OpenCV") {
  const BoardSpec c = parse_board_spec("chessboard:4x3:0.02");
  const auto p = c.corners();
  REQUIRE(p.size() == 12);
  CHECK(p[0] == Eigen::Vector3d::Zero());
  CHECK(p[1].isApprox(Eigen::Vector3d(0.02, 0, 0)));
  CHECK(p[4].isApprox(Eigen::Vector3d(0, 0.02, 0)));
  CHECK(p[11].isApprox(Eigen::Vector3d(0.06, 0.04, 0)));
  CHECK(c.size().isApprox(Eigen::Vector2d(0.14, 0.12)));
  CHECK(c.top_left_T().isApprox(Eigen::Vector2d(-0.04, -0.04)));
  // 1000 px/m: 20 px squares. Square centres: black where (a + b) is even, margin white.
  const cv::Mat img = board_image(c, 1000.0);
  CHECK(img.cols == 140);
  CHECK(img.rows == 120);
  CHECK(img.at<unsigned char>(5, 5) == 255);
  for (int b = 0; b <= 3; ++b)
    for (int a = 0; a <= 4; ++a)
      CHECK(img.at<unsigned char>(30 + 20 * b, 30 + 20 * a) == ((a + b) % 2 ? 255 : 0));
  // Squares of 20.5 px: the pixel column 20 is half in the first (black) square.
  const cv::Mat aa = board_image(c, 1025.0);
  CHECK(std::abs(aa.at<unsigned char>(30, 20) - 127.5) <= 1.0);
  CHECK(aa.at<unsigned char>(30, 21) == 0);

  const BoardSpec a = parse_board_spec("charuco:5x4:0.04:0.03");
  const auto q = a.corners();
  REQUIRE(q.size() == 12);
  CHECK(q[5].isApprox(Eigen::Vector3d(0.04, 0.04, 0)));
  CHECK(a.size().isApprox(Eigen::Vector2d(0.28, 0.24)));
  // The image is OpenCV's drawing with a margin of one square, at whole pixels per cell.
  const double ppm = 6 * 10 / 0.03;  // 6 cells of 10 px per marker, 80 px squares
  const cv::Mat mine = board_image(a, ppm);
  auto board = cv::aruco::CharucoBoard::create(
      5, 4, 0.04f, 0.03f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
  cv::Mat theirs;
  board->draw(cv::Size(mine.cols, mine.rows), theirs, 80, 1);
  REQUIRE(theirs.size() == mine.size());
  CHECK(cv::norm(mine, theirs, cv::NORM_INF) == 0);
}

TEST_CASE("a chessboard is found at its true corners, in its own order, in any orientation") {
  const CameraModel camera = test_camera();
  for (const char* text : {"chessboard:9x6:0.025", "chessboard:7x5:0.03"}) {
    const BoardSpec spec = parse_board_spec(text);
    const bool odd = (spec.cols + spec.rows) % 2 == 1;
    for (double roll : {0.0, 0.6, 1.57, 2.5, 3.14159, -2.0, -1.2}) {
      if (!odd && std::abs(roll) > 1.5) continue;  // 180-degree ambiguous: upright views only
      const Eigen::Isometry3d X_CT = board_pose(spec, 0.55, 0.35, -0.25, roll);
      const cv::Mat view = render_view(camera, spec, X_CT);
      const auto det = detect_board(view, spec, kBudget);
      INFO(text << " roll " << roll);
      REQUIRE(det);
      REQUIRE(det->ids.size() == spec.corners().size());
      CHECK(rms_error(*det, true_corners(camera, spec, X_CT)) < 0.1);
    }
  }
}

TEST_CASE("a chessboard grid with a corner on the wrong square is not smooth; true grids are") {
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.025");
  for (const auto& distortion : kDistortions) {
    const CameraModel camera = test_camera(distortion);
    for (const Eigen::Isometry3d& X_CT :
         {board_pose(spec, 0.4, -0.3, 0.3, 0.2, {0.05, 0.03}),
          board_pose(spec, 0.35, 0.4, -0.5, 0.8, {0.0, 0.0}),
          board_pose(spec, 0.6, -0.6, 0.4, -2.4, {0.1, -0.05})}) {
      const std::vector<Eigen::Vector2d> truth = true_corners(camera, spec, X_CT);
      CHECK(chessboard_grid_is_smooth(truth, spec.cols, spec.rows));
      // The last corner of a row, or one inside, moved onto the next square.
      for (const int i : {spec.cols - 1, 2 * spec.cols + 4}) {
        std::vector<Eigen::Vector2d> wrong = truth;
        wrong[static_cast<size_t>(i)] += truth[1] - truth[0];
        CHECK_FALSE(chessboard_grid_is_smooth(wrong, spec.cols, spec.rows));
      }
    }
  }
}

TEST_CASE("a chessboard is found through lens distortion, and a partial one is refused") {
  const CameraModel camera = test_camera(kDistortions[1]);
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.025");
  const Eigen::Isometry3d X_CT = board_pose(spec, 0.4, -0.3, 0.3, 0.2, {0.05, 0.03});
  const auto det = detect_board(render_view(camera, spec, X_CT), spec, kBudget);
  REQUIRE(det);
  CHECK(rms_error(*det, true_corners(camera, spec, X_CT)) < 0.1);
  // A third of the board out of the image.
  const Eigen::Isometry3d X_out = board_pose(spec, 0.4, 0.0, 0.0, 0.0, {0.17, 0.0});
  CHECK_FALSE(detect_board(render_view(camera, spec, X_out, 1), spec, kBudget));
}

TEST_CASE("a ChArUco board is found at its true corners, also partly seen") {
  const CameraModel camera = test_camera(kDistortions[0]);
  const BoardSpec spec = parse_board_spec("charuco:7x5:0.04:0.03");
  for (double roll : {0.0, 2.0, -2.8}) {
    const Eigen::Isometry3d X_CT = board_pose(spec, 0.6, 0.3, 0.3, roll);
    const auto det = detect_board(render_view(camera, spec, X_CT), spec, kBudget);
    INFO("roll " << roll);
    REQUIRE(det);
    CHECK(det->ids.size() == spec.corners().size());
    CHECK(rms_error(*det, true_corners(camera, spec, X_CT)) < 0.1);
  }
  const Eigen::Isometry3d X_part = board_pose(spec, 0.5, 0.0, 0.2, 0.0, {0.2, 0.0});
  const auto det = detect_board(render_view(camera, spec, X_part), spec, kBudget);
  REQUIRE(det);
  CHECK(det->ids.size() >= 4);
  CHECK(det->ids.size() < spec.corners().size());
  const auto truth = true_corners(camera, spec, X_part);
  for (size_t i = 0; i < det->ids.size(); ++i) {
    const Eigen::Vector2d& t = truth[static_cast<size_t>(det->ids[i])];
    CHECK((t.array() >= 0).all());
    CHECK(t.x() < camera.width);
  }
  CHECK(rms_error(*det, truth) < 0.1);
}

namespace {

/// The built-in I4 scene at the nominal geometry, with board `text` on the mast.
Scene i4_scene(const i4::I4Model& model, const SceneFile& file, const char* text) {
  Scene scene;
  scene.model = &model;
  scene.xi = model.nominal().values();
  scene.setup.X_CB = file.X_BC.inverse();
  scene.setup.X_ET = file.X_ET;
  scene.camera = file.camera;
  scene.board = parse_board_spec(text);
  return scene;
}

}  // namespace

TEST_CASE("boards on the rendered I4 end-effector are found at the renderer's true corners") {
  const i4::I4Model model;
  const SceneFile file = default_scene("i4");
  RenderOptions options;
  options.supersampling = 3;
  options.blur_sigma_px = 0.5;
  for (const char* text : {"chessboard:9x6:0.04", "charuco:7x5:0.05:0.035"}) {
    Scene scene = i4_scene(model, file, text);
    // The board centred on E, held 0.15 m toward the camera, in front of the rods.
    scene.setup.X_ET = centred_board_pose(scene.board, file.X_BC);
    scene.setup.X_ET.translation() -= 0.15 * file.X_BC.linear().col(2);
    for (const Eigen::Vector4d X :
         {Eigen::Vector4d(0.75, 0.0, -0.6, 0.0), Eigen::Vector4d(0.72, 0.05, -0.62, 0.15),
          Eigen::Vector4d(0.78, -0.05, -0.58, -0.15)}) {
      scene.q = model.ikm(scene.xi, Eigen::VectorXd(X));
      const Rendering r = render(scene, options);
      const auto det = detect_board(r.image, scene.board, kBudget);
      INFO(text << " at " << X.transpose());
      REQUIRE(det);
      CHECK(det->ids.size() == scene.board.corners().size());
      CHECK(rms_error(*det, r.corner_pixels) < 0.1);
    }
  }
}

namespace {

/// X_CT moved by `dp_T` (m, in T) and turned by `dw_T` (rad, about T's axes).
Eigen::Isometry3d nudged(const Eigen::Isometry3d& X_CT, const Eigen::Vector3d& dp_T,
                         const Eigen::Vector3d& dw_T) {
  Eigen::Isometry3d X = X_CT;
  X.translate(dp_T);
  X.rotate(Eigen::AngleAxisd(dw_T.norm(), dw_T.normalized()));
  return X;
}

}  // namespace

TEST_CASE("near a predicted pose a board is found at the renderer's true corners, and only there") {
  const i4::I4Model model;
  const SceneFile file = default_scene("i4");
  RenderOptions options;
  options.supersampling = 3;
  options.blur_sigma_px = 0.6;
  options.noise_sd = 1.0;
  for (const char* text : {"chessboard:7x4:0.04", "charuco:8x6:0.05:0.037"}) {
    Scene scene = i4_scene(model, file, text);  // the board on the mast, above the rods
    scene.q = model.ikm(scene.xi, Eigen::VectorXd(Eigen::Vector4d(0.72, 0.05, -0.62, 0.15)));
    const Rendering r = render(scene, options);
    const std::size_t all = scene.board.corners().size();
    const auto cold = detect_board(r.image, scene.board, kBudget);
    REQUIRE(cold);
    INFO(text);
    // Predictions off by up to 10 mm and 15 mrad (a few px), and by most of a square.
    const double s = scene.board.square;
    for (const auto& [dp, dw] : std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>{
             {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}},
             {{0.006, -0.008, 0.01}, {0.01, -0.015, 0.01}},
             {{0.8 * s, 0.0, 0.0}, {0.0, 0.0, 0.0}},
             {{-0.6 * s, 0.7 * s, 0.0}, {0.0, 0.0, 0.02}}}) {
      INFO("prediction off by " << dp.transpose() << " m, " << dw.transpose() << " rad");
      const auto det = detect_board_near(r.image, scene.board, scene.camera,
                                         nudged(r.X_CT, dp, dw), kBudget);
      REQUIRE(det);
      CHECK(rms_error(*det, r.corner_pixels) < 0.1);
      if (scene.board.type == BoardSpec::Type::kChessboard) CHECK(det->ids.size() == all);
      // The same corners as the whole-frame search.
      CHECK(det->ids == cold->ids);
    }
    // Predicted three squares away: the chessboard's match fails (its window reaches about a
    // square), the ChArUco board's markers still name their corners. No board: nothing.
    const auto far = detect_board_near(r.image, scene.board, scene.camera,
                                       nudged(r.X_CT, {3 * s, 3 * s, 0.0}, {0, 0, 0}), kBudget);
    if (scene.board.type == BoardSpec::Type::kChessboard) {
      CHECK_FALSE(far);
    } else {
      REQUIRE(far);
      CHECK(rms_error(*far, r.corner_pixels) < 0.1);
    }
    RenderOptions without = options;
    without.draw_board = false;
    CHECK_FALSE(detect_board_near(render(scene, without).image, scene.board, scene.camera, r.X_CT,
                                  kBudget));
    if (scene.board.type == BoardSpec::Type::kChessboard) {
      // A bright rod across two of its corners: they fail the four-squares test and are
      // dropped, the rest are found at their true pixels.
      cv::Mat crossed = r.image.clone();
      const int hit = scene.board.cols + 1;
      const Eigen::Vector2d a = r.corner_pixels[0], b = r.corner_pixels[static_cast<std::size_t>(hit)];
      cv::line(crossed, cv::Point2d(a.x(), a.y()), cv::Point2d(b.x(), b.y()), cv::Scalar(230), 3);
      const auto partial = detect_board_near(crossed, scene.board, scene.camera, r.X_CT, kBudget);
      REQUIRE(partial);
      CHECK(std::find(partial->ids.begin(), partial->ids.end(), 0) == partial->ids.end());
      CHECK(std::find(partial->ids.begin(), partial->ids.end(), hit) == partial->ids.end());
      CHECK(partial->ids.size() + 4 >= all);
      CHECK(static_cast<std::size_t>(partial->dropped_glare + partial->dropped_shadow) +
                partial->ids.size() ==
            all);
      CHECK(rms_error(*partial, r.corner_pixels) < 0.1);
    }
    cv::Mat noise(r.image.size(), CV_8U);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    CHECK_FALSE(detect_board_near(noise, scene.board, scene.camera, r.X_CT, kBudget));
    CHECK_FALSE(detect_board_near(cv::Mat(r.image.size(), CV_8U, cv::Scalar(0)), scene.board,
                                  scene.camera, r.X_CT, kBudget));
  }
}

TEST_CASE("images without a board give nothing, other image types an error") {
  const cv::Mat black(768, 1024, CV_8U, cv::Scalar(0));
  cv::Mat noise(768, 1024, CV_8U);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat blurred;
  cv::GaussianBlur(noise, blurred, cv::Size(0, 0), 2.0);
  cv::normalize(blurred, blurred, 0, 255, cv::NORM_MINMAX);
  for (const char* text : {"chessboard:9x6:0.025", "charuco:7x5:0.04:0.03"}) {
    const BoardSpec spec = parse_board_spec(text);
    CHECK_FALSE(detect_board(black, spec, kBudget));
    CHECK_FALSE(detect_board(noise, spec, kBudget));
    CHECK_FALSE(detect_board(blurred, spec, kBudget));
    // The board image itself is fine; a colour image or an empty one is not.
    cv::Mat colour;
    cv::cvtColor(black, colour, cv::COLOR_GRAY2BGR);
    CHECK_THROWS_AS(detect_board(colour, spec), InputError);
    CHECK_THROWS_AS(detect_board(cv::Mat(), spec), InputError);
    cv::Mat f;
    black.convertTo(f, CV_32F);
    CHECK_THROWS_AS(detect_board(f, spec), InputError);
  }
}

namespace {

/// A 1024 x 768 rendered view of `spec` (chessboard:9x6:0.01) with squares of `square_px`
/// at the image centre, tilted a little; noise 1 grey level, blur 0.7 px.
Rendering small_board_view(const BoardSpec& spec, double square_px, bool draw_board = true) {
  const CameraModel camera = paper_camera();
  const double z = spec.square * camera.K(0, 0) / square_px;
  RenderOptions options;
  options.supersampling = 3;
  options.blur_sigma_px = 0.7;
  options.noise_sd = 1.0;
  options.seed = 5;
  options.draw_board = draw_board;
  return render_board(camera, spec, board_pose(spec, z, 0.2, -0.15, 0.2, {0.02 * z, 0.01 * z}),
                      options);
}

}  // namespace

// detect_chessboard searches a copy at most 512 px wide first, then the full image. In a
// 1024 x 768 frame, squares of 8 px are 4 px in the copy: too small for it.
TEST_CASE(
    "the chessboard search: a 1024 x 768 frame without a board is rejected, one with "
    "12 px squares found") {
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.01");
  const cv::Size pattern(spec.cols, spec.rows);
  // The renderer's background alone, and the board seen from behind (a plain plate).
  CHECK_FALSE(detect_board(small_board_view(spec, 12.0, false).image, spec, kBudget));
  const CameraModel camera = paper_camera();
  const Eigen::Isometry3d X_back = board_pose(spec, 0.6, 0.0, M_PI, 0.0);
  CHECK_FALSE(detect_board(render_board(camera, spec, X_back, {}).image, spec, kBudget));
  const Rendering r = small_board_view(spec, 12.0);
  const auto det = detect_board(r.image, spec, kBudget);
  REQUIRE(det);
  REQUIRE(det->ids.size() == spec.corners().size());
  CHECK(rms_error(*det, r.corner_pixels) < 0.1);
  // The premise of the test below: at 8 px OpenCV finds the board in the full image only.
  const Rendering tiny = small_board_view(spec, 8.0);
  cv::Mat copy;
  cv::resize(tiny.image, copy, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  std::vector<cv::Point2f> found;
  CHECK_FALSE(cv::findChessboardCornersSB(copy, pattern, found, cv::CALIB_CB_NORMALIZE_IMAGE));
  CHECK(cv::findChessboardCornersSB(tiny.image, pattern, found, cv::CALIB_CB_NORMALIZE_IMAGE));
}

// With a budget of seconds (camera calibration), the full image is searched too; under
// the observers' half second, only when cv::checkChessboard sees a board there, which it
// does not below ~13 px squares.
TEST_CASE("with time to spare, the chessboard search finds squares too small for its copy") {
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.01");
  for (const double square_px : {8.0, 9.0}) {
    const Rendering r = small_board_view(spec, square_px);
    const auto det = detect_board(r.image, spec, kBudget);
    INFO("squares of " << square_px << " px");
    REQUIRE(det);
    REQUIRE(det->ids.size() == spec.corners().size());
    CHECK(rms_error(*det, r.corner_pixels) < 0.1);
  }
}

TEST_CASE("near a predicted pose, chessboards of 6 to 9 px squares are found") {
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.01");
  const CameraModel camera = paper_camera();
  for (const double square_px : {6.0, 8.0, 9.0}) {
    const Rendering r = small_board_view(spec, square_px);
    INFO("squares of " << square_px << " px");
    const auto det = detect_board_near(r.image, spec, camera,
                                       nudged(r.X_CT, {0.003, -0.002, 0.01}, {0.01, 0.0, 0.01}),
                                       kBudget);
    REQUIRE(det);
    REQUIRE(det->ids.size() == spec.corners().size());
    CHECK(rms_error(*det, r.corner_pixels) < 0.1);
  }
}

TEST_CASE("pmcal camera calibrate recovers the intrinsics of distorted views within their sd") {
  const fs::path dir = testing::scratch_dir("camera_cli");
  CameraModel truth = test_camera({-0.25, 0.08, 0.0008, -0.0005, 0.0});
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.03");
  const std::vector<std::array<double, 6>> poses = {
      {0.55, 0.0, 0.0, 0.0, 0.0, 0.0},      {0.5, 0.45, 0.0, 0.1, 0.04, 0.0},
      {0.5, -0.45, 0.1, -0.1, -0.04, 0.02}, {0.55, 0.0, 0.5, 0.3, 0.0, 0.05},
      {0.5, 0.1, -0.5, -0.3, 0.03, -0.04},  {0.45, 0.3, 0.3, 1.4, 0.08, 0.06},
      {0.6, -0.3, -0.3, 3.0, -0.08, -0.05}, {0.5, 0.25, -0.3, -1.6, 0.08, -0.06}};
  // Views through the renderer, as a camera takes them: anti-aliased, blurred, noisy.
  RenderOptions options;
  options.supersampling = 2;
  options.blur_sigma_px = 0.7;
  options.noise_sd = 1.0;
  std::string images;
  for (size_t k = 0; k < poses.size(); ++k) {
    const auto& p = poses[k];
    options.seed = 10 + k;
    const cv::Mat view =
        render_board(truth, spec, board_pose(spec, p[0], p[1], p[2], p[3], {p[4], p[5]}), options)
            .image;
    const fs::path file = dir / fmt::format("view{}.png", k);
    REQUIRE(cv::imwrite(file.string(), view));
    images += " '" + file.string() + "'";
  }
  const cv::Mat empty(truth.height, truth.width, CV_8U, cv::Scalar(90));
  REQUIRE(cv::imwrite((dir / "empty.png").string(), empty));

  const fs::path out = dir / "camera.yaml";
  const testing::Run run = testing::run_pmcal_in(
      dir, fmt::format("camera calibrate --board {} -o '{}'{} '{}'", spec.text(), out.string(),
                       images, (dir / "empty.png").string()));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(run.err.find("empty.png") != std::string::npos);
  CHECK(run.out.find("rms reprojection error") != std::string::npos);
  const CameraModel cam = read_camera(out);
  cv::FileStorage fs(out.string(), cv::FileStorage::READ);
  cv::Mat sd;
  fs["intrinsics_std_deviations"] >> sd;
  REQUIRE(sd.total() >= 4);
  const double rms = fs["avg_reprojection_error"];
  CHECK(rms < 0.1);
  CHECK(fs["view_names"].size() == poses.size());
  const double truth_values[4] = {truth.K(0, 0), truth.K(1, 1), truth.K(0, 2), truth.K(1, 2)};
  const double got[4] = {cam.K(0, 0), cam.K(1, 1), cam.K(0, 2), cam.K(1, 2)};
  for (int i = 0; i < 4; ++i) {
    INFO("intrinsic " << i << ": " << got[i] << " truth " << truth_values[i] << " sd "
                      << sd.at<double>(i));
    CHECK(sd.at<double>(i) > 0);
    CHECK(sd.at<double>(i) < 1.0);
    CHECK(std::abs(got[i] - truth_values[i]) < 3 * sd.at<double>(i));
  }
  CHECK(std::abs(cam.distortion[0] - truth.distortion[0]) < 3 * sd.at<double>(4));

  // The board geometry identified too: corner spacing within 0.1 mm of the truth.
  const fs::path out_ro = dir / "camera_ro.yaml";
  const testing::Run ro = testing::run_pmcal_in(
      dir, fmt::format("camera calibrate --release-object --fix-k3 --json --board {} -o '{}'{}",
                       spec.text(), out_ro.string(), images));
  INFO(ro.out << ro.err);
  REQUIRE(ro.exit_code == 0);
  CHECK(ro.out.find("\"rms_px\"") != std::string::npos);
  cv::FileStorage fs_ro(out_ro.string(), cv::FileStorage::READ);
  cv::Mat points;
  fs_ro["board_points"] >> points;
  REQUIRE(points.rows == static_cast<int>(spec.corners().size()));
  cv::Mat points_sd;
  fs_ro["board_points_std_deviations"] >> points_sd;
  REQUIRE(points_sd.size() == points.size());
  // Errors against their standard deviations: RMS of the normalised errors near 1; the
  // fixed corners (0, last of the first row, last) have none.
  const auto p_T = spec.corners();
  double sum = 0;
  int n = 0;
  for (int i = 0; i < points.rows; ++i)
    for (int j = 0; j < 3; ++j) {
      const double e = points.at<double>(i, j) - p_T[static_cast<size_t>(i)][j];
      CHECK(std::abs(e) < 5e-4);
      if (points_sd.at<double>(i, j) > 0) {
        sum += std::pow(e / points_sd.at<double>(i, j), 2);
        ++n;
      } else {
        CHECK(std::abs(e) < 1e-7);  // float storage
      }
    }
  REQUIRE(n > 100);
  INFO("RMS of the normalised board point errors " << std::sqrt(sum / n));
  CHECK(std::sqrt(sum / n) < 2.0);
  CHECK(read_camera(out_ro).distortion[4] == 0.0);
  fs::remove_all(dir);
}

TEST_CASE("calibrate_camera on images in memory: truth within 3 sd, boardless views skipped") {
  const CameraModel truth = test_camera({-0.2, 0.05, 0.0, 0.0, 0.0});
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.03");
  const std::vector<std::array<double, 6>> poses = {
      {0.55, 0.0, 0.0, 0.0, 0.0, 0.0},     {0.5, 0.45, 0.0, 0.1, 0.04, 0.0},
      {0.5, -0.45, 0.1, -0.1, -0.04, 0.02}, {0.55, 0.0, 0.5, 0.3, 0.0, 0.05},
      {0.5, 0.1, -0.5, -0.3, 0.03, -0.04}, {0.45, 0.3, 0.3, 1.4, 0.08, 0.06}};
  RenderOptions options;
  options.supersampling = 2;
  options.blur_sigma_px = 0.7;
  options.noise_sd = 1.0;
  std::vector<CalibrationView> views;
  for (size_t k = 0; k < poses.size(); ++k) {
    const auto& p = poses[k];
    options.seed = 40 + k;
    views.push_back({fmt::format("view {}", k),
                     render_board(truth, spec, board_pose(spec, p[0], p[1], p[2], p[3], {p[4], p[5]}),
                                  options)
                         .image});
  }
  views.push_back({"grey", cv::Mat(truth.height, truth.width, CV_8U, cv::Scalar(90))});
  const CameraCalibration cal = calibrate_camera(spec, views);
  REQUIRE(cal.skipped == std::vector<std::string>{"grey"});
  REQUIRE(cal.stats.views.size() == poses.size());
  const double want[4] = {truth.K(0, 0), truth.K(1, 1), truth.K(0, 2), truth.K(1, 2)};
  const double got[4] = {cal.camera.K(0, 0), cal.camera.K(1, 1), cal.camera.K(0, 2),
                         cal.camera.K(1, 2)};
  for (int i = 0; i < 4; ++i) {
    INFO("intrinsic " << i << ": " << got[i] << " truth " << want[i] << " sd "
                      << cal.stats.intrinsics_sd[i]);
    CHECK(std::abs(got[i] - want[i]) < 3 * cal.stats.intrinsics_sd[i]);
  }
  // Two usable views are too few; a view of another size is named.
  const std::vector<CalibrationView> two(views.begin(), views.begin() + 2);
  CHECK_THROWS_WITH(calibrate_camera(spec, two), Catch::Contains("found in 2 usable images"));
  // ... and the views skipped are named in the refusal, since no result lists them.
  const std::vector<CalibrationView> two_and_grey = {views[0], views[1], views.back()};
  CHECK_THROWS_WITH(calibrate_camera(spec, two_and_grey), Catch::Contains("(skipped: grey"));
  std::vector<CalibrationView> mixed(views.begin(), views.begin() + 3);
  mixed.push_back({"small", cv::Mat(100, 100, CV_8U, cv::Scalar(0))});
  CHECK_THROWS_WITH(calibrate_camera(spec, mixed), Catch::Contains("image 'small' is 100 x 100"));
}

TEST_CASE("pmcal camera calibrate refuses bad input and writes nothing") {
  const fs::path dir = testing::scratch_dir("camera_cli_bad");
  const BoardSpec spec = parse_board_spec("chessboard:9x6:0.03");
  const CameraModel camera = test_camera();
  std::string images;
  for (int k = 0; k < 2; ++k) {
    const fs::path file = dir / fmt::format("v{}.png", k);
    cv::imwrite(file.string(),
                render_view(camera, spec, board_pose(spec, 0.55, 0.3 * k, 0.2, 0.1), 1));
    images += " '" + file.string() + "'";
  }
  testing::write_file(dir, "corrupt.png", "\x89PNG\r\n\x1a\n not really");
  const fs::path out = dir / "camera.yaml";
  auto run = [&](const std::string& args) {
    return testing::run_pmcal_in(dir, "camera calibrate -o '" + out.string() + "' " + args);
  };
  const testing::Run two = run("--board " + spec.text() + images);
  CHECK(two.exit_code == 1);
  CHECK(two.err.find("at least 3") != std::string::npos);
  const testing::Run corrupt =
      run("--board " + spec.text() + images + " '" + (dir / "corrupt.png").string() + "'");
  CHECK(corrupt.exit_code == 1);
  CHECK(corrupt.err.find("corrupt.png") != std::string::npos);
  const testing::Run missing = run("--board " + spec.text() + images + " nowhere.png");
  CHECK(missing.exit_code == 1);
  CHECK(missing.err.find("nowhere.png") != std::string::npos);
  const testing::Run bad_spec = run("--board chessboard:9x6" + images);
  CHECK(bad_spec.exit_code == 1);
  CHECK(bad_spec.err.find("chessboard:9x6") != std::string::npos);
  CHECK_FALSE(fs::exists(out));

  const testing::Run board =
      testing::run_pmcal_in(dir, "camera board --board charuco:5x4:0.04:0.03 --dpi 150 -o '" +
                                     (dir / "board.png").string() + "'");
  CHECK(board.exit_code == 0);
  const cv::Mat printed = cv::imread((dir / "board.png").string(), cv::IMREAD_UNCHANGED);
  CHECK(printed.type() == CV_8UC1);
  CHECK(printed.cols == static_cast<int>(std::lround(0.28 * 150 / 0.0254)));
  fs::remove_all(dir);
}
