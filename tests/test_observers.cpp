// The board and legs observers on rendered images, against the renderer's ground
// truth, and `pmcal observe` on a small rendered dataset.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_helpers.hpp"
#include "i4_kernel.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/identification/dataset.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/vision/observe.hpp"
#include "pmcal/vision/observer.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal/core/so3.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using namespace pmcal;

namespace {

const i4::I4Model kModel;

const PluginLoader& loader() {
  static const PluginLoader l({PMCAL_TEST_PLUGIN_DIR}, false);
  return l;
}

/// The built-in I4 scene at pose X, with its board changed (see below).
Scene scene_at(const Eigen::VectorXd& X) {
  static const SceneFile file = default_scene("i4");
  Scene s;
  s.model = &kModel;
  s.xi = kModel.nominal().values();
  s.q = kModel.ikm(s.xi, X);
  s.setup.X_CB = file.X_BC.inverse();
  s.setup.X_ET = file.X_ET;
  s.camera = file.camera;
  // A board without 180-degree symmetry (8 x 5 squares), centred where the scene's is.
  s.board = parse_board_spec("chessboard:7x4:0.04");
  const auto centre = [](const BoardSpec& b) {
    const Eigen::Vector2d c = b.top_left_T() + b.size() / 2;
    return Eigen::Vector3d(c.x(), c.y(), 0.0);
  };
  s.setup.X_ET.translation() += file.X_ET.linear() * (centre(file.board) - centre(s.board));
  return s;
}

Eigen::VectorXd pose(double x, double y, double z, double t) {
  return (Eigen::VectorXd(4) << x, y, z, t).finished();
}

RenderOptions noisy(double noise_sd, std::uint64_t seed) {
  RenderOptions o;
  o.supersampling = 3;
  o.blur_sigma_px = 0.5;
  o.noise_sd = noise_sd;
  o.seed = seed;
  return o;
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

Sample sample_of(const Scene& s) {
  Sample sample;
  sample.image = "test";
  sample.q = s.q;
  return sample;
}

}  // namespace

TEST_CASE("board pose within its reported standard deviations") {
  const auto board = load_observer(loader(), "board");
  int checked = 0;
  for (int k = 0; k < 4; ++k) {
    const Scene s = scene_at(pose(0.65 + 0.07 * k, -0.05 + 0.03 * k, -0.6 + 0.04 * k, 0.02 * k));
    const Rendering r = render(s, noisy(0.5, 10 + k));
    Sample sample = sample_of(s);
    const ObserverReport report = board->observe(context_of(s, false), r.image, sample, nullptr);
    INFO(fmt::format("pose {}: {}", k, fmt::join(report.missing, "; ")));
    CHECK(sample.board);
    if (!sample.board) continue;
    const Eigen::Vector3d dp = sample.board->X_CT.translation() - r.X_CT.translation();
    const Eigen::Vector3d dw = log_so3(sample.board->X_CT.linear() * r.X_CT.linear().transpose());
    Eigen::Matrix<double, 6, 1> e;
    e << dp, dw;
    INFO("error " << e.transpose() << "\nsigma " << sample.board->sigma.transpose());
    CHECK((e.array().abs() < 4.0 * sample.board->sigma.array()).all());
    // And the standard deviations are not vacuous: below 2 mm and 10 mrad for this small board.
    CHECK(sample.board->sigma.head<3>().maxCoeff() < 2e-3);
    CHECK(sample.board->sigma.tail<3>().maxCoeff() < 1e-2);
    ++checked;
  }
  CHECK(checked == 4);
}

TEST_CASE("board pose: the full covariance holds, near a predicted pose too, and a board seen in one corner is refused") {
  // The default experiment's ChArUco board on its mast: the error's chi-square under the
  // full covariance, over 6 degrees of freedom, averaged over poses.
  const auto board = load_observer(loader(), "board");
  const SceneFile file = default_scene("i4");
  double chi2 = 0;
  int n = 0;
  for (int k = 0; k < 6; ++k) {
    Scene s = scene_at(pose(0.65 + 0.04 * k, -0.05 + 0.02 * k, -0.62 + 0.02 * k, 0.03 - 0.01 * k));
    s.board = parse_board_spec("charuco:8x6:0.05:0.037");
    s.setup.X_ET.translation() = Eigen::Vector3d(-0.15, 0.1, 0.3);
    Rendering r = render(s, noisy(1.0, 20 + k));
    Sample sample = sample_of(s);
    board->observe(context_of(s, false), r.image, sample, nullptr);
    REQUIRE(sample.board);
    REQUIRE(sample.board->covariance);
    Eigen::Matrix<double, 6, 1> e;
    e << sample.board->X_CT.translation() - r.X_CT.translation(),
        log_so3(sample.board->X_CT.linear() * r.X_CT.linear().transpose());
    chi2 += e.dot(sample.board->covariance->ldlt().solve(e)) / 6;
    ++n;
    // With a camera pose (4 mm and 3 mrad off) the board is looked for near its prediction
    // (detect_board_near): the same corners, so the same pose, to a hundredth of its sd.
    ObserverContext posed = context_of(s, true);
    posed.setup->X_CB.pretranslate(Eigen::Vector3d(0.003, 0.0, -0.0025));
    posed.setup->X_CB.prerotate(Eigen::AngleAxisd(0.003, Eigen::Vector3d::UnitY()));
    const Eigen::Isometry3d X_CT_predicted =
        posed.setup->X_CB * s.model->end_effector(s.xi, s.model->dkm(s.xi, s.q)) * s.setup.X_ET;
    REQUIRE(detect_board_near(r.image, s.board, s.camera, X_CT_predicted));  // not the fallback
    Sample near = sample_of(s);
    board->observe(posed, r.image, near, nullptr);
    REQUIRE(near.board);
    Eigen::Matrix<double, 6, 1> d;
    d << near.board->X_CT.translation() - sample.board->X_CT.translation(),
        log_so3(near.board->X_CT.linear() * sample.board->X_CT.linear().transpose());
    CHECK(std::sqrt(d.dot(sample.board->covariance->ldlt().solve(d))) < 0.01);
    if (k > 0) continue;
    // The same image with the board painted over beyond x_T = 0.175 m or y_T = 0.125 m:
    // 12 corners are left, a quarter of the corner area, leaving the tilt to one corner.
    cv::Mat masked = r.image.clone();
    for (const auto& [lo, hi] : {std::pair{Eigen::Vector2d(0.175, -0.1), Eigen::Vector2d(0.4, 0.3)},
                                 std::pair{Eigen::Vector2d(-0.1, 0.125), Eigen::Vector2d(0.4, 0.3)}}) {
      std::vector<cv::Point> quad;
      for (const Eigen::Vector2d& c : {lo, Eigen::Vector2d(hi.x(), lo.y()), hi, Eigen::Vector2d(lo.x(), hi.y())}) {
        const auto px = s.camera.project(r.X_CT * Eigen::Vector3d(c.x(), c.y(), 0.0));
        REQUIRE(px);
        quad.emplace_back(static_cast<int>(std::lround(px->x())), static_cast<int>(std::lround(px->y())));
      }
      cv::fillConvexPoly(masked, quad, cv::Scalar(70));
    }
    Sample partial = sample_of(s);
    const ObserverReport report = board->observe(context_of(s, false), masked, partial, nullptr);
    INFO(fmt::format("{}", fmt::join(report.missing, "; ")));
    CHECK_FALSE(partial.board);
    REQUIRE(report.missing.size() == 1);
    CHECK_THAT(report.missing[0], Catch::Contains("of the board's corner area"));
  }
  INFO("mean chi-square / 6: " << chi2 / n);
  CHECK(chi2 / n < 3.0);
  CHECK(chi2 / n > 0.1);
}

TEST_CASE("rod lines within their reported standard deviations") {
  const auto legs = load_observer(loader(), "legs");
  const Scene s = scene_at(pose(0.75, 0.0, -0.6, 0.0));
  const Rendering r = render(s, noisy(0.5, 3));
  Sample sample = sample_of(s);
  cv::Mat overlay;
  cv::cvtColor(r.image, overlay, cv::COLOR_GRAY2BGR);
  const ObserverReport report = legs->observe(context_of(s, true), r.image, sample, &overlay);
  INFO(fmt::format("{}", fmt::join(report.missing, "; ")));
  int visible = 0;
  for (const RodTruth& t : r.rods) visible += t.visible_fraction > 0.5;
  CHECK(static_cast<int>(sample.rods.size()) >= visible - 1);
  int lines = 0;
  for (const RodObservation& obs : sample.rods) {
    const RodTruth& t = r.rods.at(static_cast<std::size_t>(obs.rod));
    const double angle = std::acos(std::min(1.0, obs.u_C.dot(t.u_C)));
    INFO("rod " << obs.rod << ": angle " << angle << " sigma_u " << obs.sigma_u);
    CHECK(angle < 4.0 * obs.sigma_u);
    CHECK(obs.sigma_u < (obs.m_C ? 0.05 : 0.1));  // a direction only: twice the sd
    if (!obs.m_C) continue;  // a direction only: a parallel rod beside it
    ++lines;
    const Eigen::Vector3d p = obs.u_C.cross(*obs.m_C), p_true = t.u_C.cross(t.m_C);
    INFO("position error " << (p - p_true).transpose() << " sigma_m " << obs.sigma_m);
    CHECK(((p - p_true).array().abs() < 4.0 * obs.sigma_m).all());
  }
  CHECK(lines >= 2);
}

TEST_CASE("rods side by side in the image: no line made of a neighbour's edges") {
  // The default experiment's scene: there the two rods of legs 1 and 2 lie 0 to 4 px apart.
  // Each line must agree with the renderer's truth under its full covariance; beside its
  // parallel twin a rod may give its direction only, never a line through the gap.
  const auto legs = load_observer(loader(), "legs");
  const SceneFile file = default_scene("i4");
  int lines = 0, directions = 0;
  for (const Eigen::VectorXd& X : {pose(0.75, 0.0, -0.6, 0.0), pose(0.7, 0.05, -0.62, 0.03),
                                   pose(0.8, -0.05, -0.58, -0.03)}) {
    // Rendered with the experiment's true geometry, predicted with the nominal one.
    ParameterSet truth = kModel.nominal();
    for (const auto& [name, value] : {std::pair{"L", 0.9949}, std::pair{"D", 0.0703},
                                      std::pair{"q02", 1.3886}, std::pair{"q04", 1.3890}})
      truth.set(name, value);
    Scene s = scene_at(X);
    s.xi = truth.values();
    s.q = kModel.ikm(s.xi, X);
    s.board = parse_board_spec("charuco:8x6:0.05:0.037");
    s.setup.X_ET = centred_board_pose(s.board, file.X_BC);
    const Rendering r = render(s, noisy(1.0, 5));
    Sample sample = sample_of(s);
    ObserverContext c = context_of(s, true);
    c.xi = kModel.nominal().values();
    const ObserverReport report = legs->observe(c, r.image, sample, nullptr);
    INFO(fmt::format("{}", fmt::join(report.missing, "; ")));
    for (const RodObservation& obs : sample.rods) {
      const RodTruth& t = r.rods.at(static_cast<std::size_t>(obs.rod));
      REQUIRE(obs.covariance);
      // Errors across the true line: (du.e1, du.e2, dp.e1, dp.e2), p the point nearest C.
      const Eigen::Vector3d e1 = t.u_C.unitOrthogonal(), e2 = t.u_C.cross(e1);
      Eigen::Matrix<double, 4, 6> E = Eigen::Matrix<double, 4, 6>::Zero();
      E.block<1, 3>(0, 0) = e1.transpose();
      E.block<1, 3>(1, 0) = e2.transpose();
      E.block<1, 3>(2, 3) = e1.transpose();
      E.block<1, 3>(3, 3) = e2.transpose();
      Eigen::Matrix<double, 6, 1> error;
      error << obs.u_C - t.u_C,
          obs.m_C ? Eigen::Vector3d(obs.u_C.cross(*obs.m_C) - t.u_C.cross(t.m_C))
                  : Eigen::Vector3d::Zero();
      const Eigen::Index n = obs.m_C ? 4 : 2;
      const Eigen::VectorXd e = (E * error).head(n);
      const Eigen::MatrixXd S =
          (E * rod_direction_point_covariance(obs) * E.transpose()).topLeftCorner(n, n);
      const double chi2 = e.dot(S.ldlt().solve(e));
      INFO("rod " << obs.rod << (obs.m_C ? " line" : " direction") << ": chi-square " << chi2);
      // 4 (2) degrees of freedom: 40 (30) is far beyond noise, far below a neighbour's edge.
      CHECK(chi2 < (obs.m_C ? 40.0 : 30.0));
      (obs.m_C ? lines : directions) += 1;
    }
  }
  CHECK(lines >= 3);
  CHECK(directions >= 3);
}

TEST_CASE("an image without a board, or black, is reported, not measured") {
  const auto board = load_observer(loader(), "board");
  const auto legs = load_observer(loader(), "legs");
  const Scene s = scene_at(pose(0.75, 0.0, -0.6, 0.0));
  RenderOptions options = noisy(1.0, 5);
  options.draw_board = false;
  const Rendering r = render(s, options);
  Sample sample = sample_of(s);
  ObserverReport report = board->observe(context_of(s, false), r.image, sample, nullptr);
  CHECK(!sample.board);
  REQUIRE(report.missing.size() == 1);
  CHECK(report.missing[0] == "board not found");

  const cv::Mat black = cv::Mat::zeros(r.image.size(), CV_8UC1);
  Sample dark = sample_of(s);
  report = board->observe(context_of(s, false), black, dark, nullptr);
  CHECK(!dark.board);
  report = legs->observe(context_of(s, true), black, dark, nullptr);
  CHECK(dark.rods.empty());
  CHECK(report.missing.size() == r.rods.size());
  for (const auto& line : report.missing)
    CHECK(line.find("too few edge points") != std::string::npos);

  // Wrong image size or type: bad input.
  const cv::Mat small = cv::Mat::zeros(100, 100, CV_8UC1);
  CHECK_THROWS_AS(board->observe(context_of(s, false), small, dark, nullptr), InputError);
  CHECK_THROWS_AS(legs->observe(context_of(s, true), small, dark, nullptr), InputError);
  // The legs observer without a camera pose.
  CHECK_THROWS_AS(legs->observe(context_of(s, false), r.image, dark, nullptr), InputError);
}

TEST_CASE("a rod out of view is reported missing, not guessed") {
  const auto legs = load_observer(loader(), "legs");
  Scene s = scene_at(pose(0.75, 0.0, -0.6, 0.0));
  // Move the camera along its x axis: the rods on one side leave the image.
  Eigen::Isometry3d X_BC = s.setup.X_CB.inverse();
  X_BC.translation() += 1.8 * X_BC.linear().col(0);
  s.setup.X_CB = X_BC.inverse();
  const Rendering r = render(s, noisy(0.5, 7));
  Sample sample = sample_of(s);
  cv::Mat overlay;
  cv::cvtColor(r.image, overlay, cv::COLOR_GRAY2BGR);
  const ObserverReport report = legs->observe(context_of(s, true), r.image, sample, &overlay);
  INFO(fmt::format("{}", fmt::join(report.missing, "; ")));
  int out_of_view = 0;
  for (const RodTruth& t : r.rods) {
    const bool measured = std::any_of(sample.rods.begin(), sample.rods.end(),
                                      [&](const RodObservation& o) { return o.rod == t.rod; });
    INFO("rod " << t.rod << " visible fraction " << t.visible_fraction);
    if (t.visible_fraction == 0.0) {
      ++out_of_view;
      CHECK(!measured);
      CHECK(std::find(report.missing.begin(), report.missing.end(),
                      fmt::format("rod {}: out of view", t.rod)) != report.missing.end());
    }
  }
  CHECK(out_of_view > 0);
  CHECK(sample.rods.size() + report.missing.size() == r.rods.size());
  for (const RodObservation& obs : sample.rods) {
    const RodTruth& t = r.rods.at(static_cast<std::size_t>(obs.rod));
    CHECK(t.visible_fraction > 0.1);
    CHECK(std::acos(std::min(1.0, obs.u_C.dot(t.u_C))) < 4.0 * obs.sigma_u);
  }
}

namespace {

/// A small rendered dataset: `count` images over the workspace, camera.yaml, joints.csv.
fs::path write_rendered_dataset(const std::string& name, int count,
                                std::vector<Rendering>* truth = nullptr) {
  const fs::path dir = testing::scratch_dir("observe_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir / "images");
  std::string joints = "image,set,q1,q2,q3,q4\n";
  Scene s = scene_at(pose(0.75, 0.0, -0.6, 0.0));
  for (int k = 0; k < count; ++k) {
    const double a = 2 * M_PI * k / count;
    const Scene sk = scene_at(
        pose(0.75 + 0.15 * std::cos(a), 0.1 * std::sin(a), -0.6 + 0.08 * (k % 2), 0.01 * k));
    const Rendering r = render(sk, noisy(0.5, 20 + k));
    const std::string image = fmt::format("img{}.png", k);
    cv::imwrite((dir / "images" / image).string(), r.image);
    joints += fmt::format("{},identification,{},{},{},{}\n", image, format_double(sk.q[0]),
                          format_double(sk.q[1]), format_double(sk.q[2]), format_double(sk.q[3]));
    if (truth) truth->push_back(r);
  }
  write_camera(dir / "camera.yaml", s.camera);
  kModel.nominal().save_yaml(dir / "geometry.yaml");
  testing::write_file(dir, "joints.csv", joints);
  testing::write_file(
      dir, "dataset.yaml",
      fmt::format("mechanism: i4\ngeometry: geometry.yaml\ncamera: camera.yaml\nimages: images\n"
                  "board: {}\n",
                  s.board.text()));
  return dir;
}

}  // namespace

TEST_CASE("observe_images: a corrupt or missing image is an InputError naming it") {
  const fs::path dir = write_rendered_dataset("corrupt", 1);
  const Scene s = scene_at(pose(0.75, 0.0, -0.6, 0.0));
  std::vector<Sample> samples(2);
  samples[0].image = "img0.png";
  samples[0].q = s.q;
  samples[1].image = "broken.png";
  samples[1].q = s.q;
  testing::write_file(dir / "images", "broken.png", "\x89PNG\r\n\x1a\n this is not an image");
  try {
    observe_images(loader(), kModel, kModel.nominal().values(), s.camera, s.board, dir / "images",
                   samples);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("broken.png") != std::string::npos);
  }
  samples[1].image = "absent.png";
  CHECK_THROWS_AS(observe_images(loader(), kModel, kModel.nominal().values(), s.camera, s.board,
                                 dir / "images", samples),
                  InputError);
}

TEST_CASE("pmcal observe on a rendered dataset") {
  std::vector<Rendering> truth;
  const fs::path dir = write_rendered_dataset("cli", 5, &truth);
  const fs::path overlay = dir / "overlay";
  const testing::Run run = testing::run_pmcal_in(
      dir, fmt::format("observe '{}' --json --overlay '{}'", dir.string(), overlay.string()));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  const Dataset data = read_dataset(dir, 4);
  REQUIRE(data.samples.size() == truth.size());
  CHECK(fs::is_regular_file(overlay / "img0.png"));
  int boards = 0, rods = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Sample& s = data.samples[k];
    if (s.board) {
      ++boards;
      CHECK((s.board->X_CT.translation() - truth[k].X_CT.translation()).norm() < 5e-3);
    }
    for (const RodObservation& obs : s.rods) {
      ++rods;
      const RodTruth& t = truth[k].rods.at(static_cast<std::size_t>(obs.rod));
      INFO("image " << k << " rod " << obs.rod);
      CHECK(std::acos(std::min(1.0, obs.u_C.dot(t.u_C))) < 4.0 * obs.sigma_u);
      // The camera was located from the nominal model: the lines sit where they are.
      if (!obs.m_C) continue;  // a direction only: a parallel rod beside it
      const Eigen::Vector3d p = obs.u_C.cross(*obs.m_C), p_true = t.u_C.cross(t.m_C);
      CHECK(((p - p_true).array().abs() < 4.0 * obs.sigma_m).all());
    }
  }
  CHECK(boards == 5);
  CHECK(rods >= 5 * 6);
  // observe_diagnostics.csv: a row per image and rod, measured ones as many as leg_lines.csv has.
  std::ifstream diagnostics(dir / "observe_diagnostics.csv");
  REQUIRE(diagnostics.good());
  std::string line;
  std::getline(diagnostics, line);
  CHECK(line == "image,observer,object,status,evidence,reason,chi2");
  int rows = 0, measured = 0;
  while (std::getline(diagnostics, line)) {
    ++rows;
    measured += line.find(",legs,rod ") != std::string::npos && line.find(",measured,") != std::string::npos;
  }
  CHECK(rows == 5 * 8);
  CHECK(measured == rods);
}

TEST_CASE("pmcal observe: missing fields are errors before any work") {
  const fs::path dir = write_rendered_dataset("nofield", 1);
  testing::write_file(
      dir, "dataset.yaml",
      "mechanism: i4\ngeometry: geometry.yaml\ncamera: camera.yaml\nimages: images\n");
  testing::Run run = testing::run_pmcal_in(dir, fmt::format("observe '{}'", dir.string()));
  CHECK(run.exit_code == 1);
  CHECK(run.err.find("'board'") != std::string::npos);
  CHECK(!fs::exists(dir / "board_poses.csv"));
  testing::write_file(
      dir, "dataset.yaml",
      "mechanism: i4\ngeometry: geometry.yaml\ncamera: camera.yaml\nimages: images\n"
      "board: chessboard:7x\n");
  run = testing::run_pmcal_in(dir, fmt::format("observe '{}'", dir.string()));
  CHECK(run.exit_code == 1);
  CHECK(run.err.find("board") != std::string::npos);
  CHECK(!fs::exists(dir / "board_poses.csv"));
}

TEST_CASE("observe_images locates the camera from board poses, then measures the rods") {
  // Board poses given (the renderer's): the legs observer alone, after initial_setup
  // and the search along the I4's shared rotation axis.
  std::vector<Rendering> truth;
  const fs::path dir = write_rendered_dataset("setup", 5, &truth);
  const Dataset data = read_dataset(dir, 4);
  std::vector<Sample> samples = data.samples;
  for (std::size_t k = 0; k < samples.size(); ++k)
    samples[k].board = BoardObservation{truth[k].X_CT, {}};
  const Scene s = scene_at(pose(0.75, 0.0, -0.6, 0.0));
  ObserveOptions options;
  options.observers = {"legs"};
  const ObserveSummary summary =
      observe_images(loader(), kModel, kModel.nominal().values(), s.camera, s.board, dir / "images",
                     samples, options);
  INFO(fmt::format("{}", fmt::join(summary.missing, "; ")));
  CHECK(summary.images == 5);
  CHECK(summary.rods >= 5 * 6);
  for (std::size_t k = 0; k < samples.size(); ++k)
    for (const RodObservation& obs : samples[k].rods) {
      const RodTruth& t = truth[k].rods.at(static_cast<std::size_t>(obs.rod));
      INFO("image " << k << " rod " << obs.rod);
      CHECK(std::acos(std::min(1.0, obs.u_C.dot(t.u_C))) < 4.0 * obs.sigma_u);
      if (!obs.m_C) continue;  // a direction only: a parallel rod beside it
      const Eigen::Vector3d p = obs.u_C.cross(*obs.m_C), p_true = t.u_C.cross(t.m_C);
      INFO("position error " << (p - p_true).transpose() << " sigma " << obs.sigma_m);
      CHECK(((p - p_true).array().abs() < 4.0 * obs.sigma_m).all());
    }
}
