// pmcal camera calibrate | board: the arguments of calibrate_camera() and its summary,
// and a printable board image (docs/camera.md).
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "commands.hpp"
#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/vision/camera_calibration.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"
#include "pmcal/core/io.hpp"

namespace pmcal::cli {

namespace {

struct CameraOptions {
  std::string board;
  std::filesystem::path output;
  std::vector<std::filesystem::path> images;
  bool release_object = false;
  bool fix_k3 = false;
  bool json = false;
  double dpi = 300;
};

int calibrate(const CameraOptions& opt) {
  const BoardSpec spec = parse_board_spec(opt.board);
  std::vector<CalibrationView> views;
  for (const std::filesystem::path& file : opt.images) {
    throw_if_interrupted();
    views.push_back({file.string(), read_grey_image(file)});
  }
  CameraCalibrationOptions options;
  options.release_object = opt.release_object;
  options.fix_k3 = opt.fix_k3;
  const CameraCalibration result = calibrate_camera(spec, views, options);
  const CameraModel& camera = result.camera;
  const CameraCalibrationStats& stats = result.stats;
  const std::vector<std::string>& missed = result.skipped;
  if (!missed.empty()) {
    std::cerr << fmt::format("pmcal: board not found in {} of {} images, skipped:\n", missed.size(),
                             opt.images.size());
    for (const std::string& m : missed) std::cerr << "  " << m << '\n';
  }
  for (const std::string& w : result.warnings) std::cerr << "pmcal: warning: " << w << '\n';
  throw_if_interrupted();  // a signal during the calibration: no intrinsics file
  write_camera(opt.output, camera, &stats);

  const std::vector<std::string>& used = stats.views;
  const double rms = stats.rms_px;
  const int n_sd = static_cast<int>(stats.intrinsics_sd.size());
  auto sd = [&](int i) { return i < n_sd ? stats.intrinsics_sd[i] : NAN; };
  if (opt.json) {
    nlohmann::json out;
    out["output"] = opt.output.string();
    out["rms_px"] = rms;
    out["views"] = nlohmann::json::array();
    for (size_t i = 0; i < used.size(); ++i)
      out["views"].push_back({{"image", used[i]}, {"rms_px", stats.per_view_rms_px[i]}});
    out["not_found"] = missed;
    out["orientation_spread_deg"] = result.orientation_spread_deg;
    out["fx"] = camera.K(0, 0);
    out["fy"] = camera.K(1, 1);
    out["cx"] = camera.K(0, 2);
    out["cy"] = camera.K(1, 2);
    out["distortion"] = std::vector<double>(camera.distortion.data(),
                                            camera.distortion.data() + camera.distortion.size());
    out["intrinsics_sd"] = std::vector<double>(
        stats.intrinsics_sd.data(), stats.intrinsics_sd.data() + stats.intrinsics_sd.size());
    std::cout << out.dump(2) << '\n';
    return 0;
  }
  std::cout << fmt::format(
      "camera: {} x {} px, {} views (board planes up to {:.0f} deg apart), rms reprojection "
      "error {:.4f} px\n",
      camera.width, camera.height, used.size(), result.orientation_spread_deg, rms);
  for (size_t i = 0; i < used.size(); ++i)
    std::cout << fmt::format("  {:8.4f} px  {}\n", stats.per_view_rms_px[i], used[i]);
  std::cout << fmt::format("fx {:.3f} +- {:.3f}  fy {:.3f} +- {:.3f}  (px)\n", camera.K(0, 0),
                           sd(0), camera.K(1, 1), sd(1));
  std::cout << fmt::format("cx {:.3f} +- {:.3f}  cy {:.3f} +- {:.3f}  (px)\n", camera.K(0, 2),
                           sd(2), camera.K(1, 2), sd(3));
  std::cout << "distortion";
  for (int i = 0; i < camera.distortion.size(); ++i)
    std::cout << fmt::format(" {:.5g}", camera.distortion[i]);
  std::cout << fmt::format("\nwritten to {}\n", opt.output.string());
  return 0;
}

int draw_board(const CameraOptions& opt) {
  const BoardSpec spec = parse_board_spec(opt.board);
  const cv::Mat image = board_image(spec, opt.dpi / 0.0254);
  std::vector<unsigned char> png;
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 9};
  PMCAL_THROW_UNLESS(cv::imencode(".png", image, png, params), InputError,
                     "cannot encode the board image of '{}'", spec.text());
  write_file_atomically(opt.output,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  const Eigen::Vector2d size = spec.size();
  std::cout << fmt::format(
      "{}: {} x {} px at {} dpi, print at 100% scale: {:.1f} x {:.1f} mm, square {:.2f} mm\n",
      opt.output.string(), image.cols, image.rows, opt.dpi, size.x() * 1e3, size.y() * 1e3,
      spec.square * 1e3);
  return 0;
}

}  // namespace

Action add_camera_command(CLI::App& app, const Globals&) {
  auto opt = std::make_shared<CameraOptions>();
  CLI::App* cmd = app.add_subcommand(
      "camera", "Calibrate the camera's intrinsics, print a board (docs/camera.md)");
  cmd->require_subcommand(1);

  CLI::App* cal = cmd->add_subcommand(
      "calibrate", "Intrinsics from images of a board (OpenCV's calibrateCamera)");
  cal->add_option("--board", opt->board,
                  "Board spec: chessboard:COLSxROWS:SQUARE or "
                  "charuco:COLSxROWS:SQUARE:MARKER[:DICT] (m)")
      ->required();
  cal->add_option("-o,--output", opt->output, "Intrinsics file to write (OpenCV YAML)")->required();
  cal->add_flag("--release-object", opt->release_object,
                "Identify the board's corner positions with the camera (calibrateCameraRO)");
  cal->add_flag("--fix-k3", opt->fix_k3, "Keep the radial coefficient k3 at zero");
  cal->add_flag("--json", opt->json, "Print the summary as JSON");
  cal->add_option("images", opt->images, "Images of the board (any format OpenCV reads)")
      ->required();

  CLI::App* board = cmd->add_subcommand("board", "Write a printable PNG of a board");
  board->add_option("--board", opt->board, "Board spec (see `pmcal camera calibrate --help`)")
      ->required();
  board->add_option("--dpi", opt->dpi, "Printer resolution, dots per inch")
      ->capture_default_str()
      ->check(CLI::Range(10.0, 2400.0));
  board->add_option("-o,--output", opt->output, "PNG file to write")->required();

  return [opt, cal]() { return cal->parsed() ? calibrate(*opt) : draw_board(*opt); };
}

}  // namespace pmcal::cli
