// pmcal camera calibrate | board: the camera's intrinsics from views of a board, and
// a printable board image (docs/camera.md).
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "commands.hpp"
#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/core/error.hpp"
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

cv::Mat read_grey_image(const std::filesystem::path& file) {
  PMCAL_THROW_UNLESS(std::filesystem::is_regular_file(file), InputError,
                     "image '{}' does not exist or is not a file", file.string());
  cv::Mat image;
  try {
    image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("cannot read image '{}': {}", file.string(), e.err));
  }
  PMCAL_THROW_UNLESS(!image.empty(), InputError,
                     "cannot read image '{}': not an image OpenCV can decode, or corrupt",
                     file.string());
  return image;
}

int calibrate(const CameraOptions& opt) {
  const BoardSpec spec = parse_board_spec(opt.board);
  const std::vector<Eigen::Vector3d> p_T = spec.corners();
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<std::string> views, missed;
  cv::Size size;
  std::filesystem::path first;
  for (const std::filesystem::path& file : opt.images) {
    const cv::Mat grey = read_grey_image(file);
    if (first.empty()) {
      size = grey.size();
      first = file;
    }
    PMCAL_THROW_UNLESS(grey.size() == size, InputError,
                       "image '{}' is {} x {} pixels, '{}' is {} x {}", file.string(), grey.cols,
                       grey.rows, first.string(), size.width, size.height);
    const std::optional<BoardDetection> det =
        detect_board(grey, spec, 10.0);  // offline: a generous budget
    if (!det || (spec.type == BoardSpec::Type::kCharuco && det->ids.size() < 6)) {
      missed.push_back(file.string());
      continue;
    }
    if (opt.release_object && det->ids.size() != p_T.size()) {
      missed.push_back(file.string() + " (board partly seen)");
      continue;
    }
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> q;
    for (size_t i = 0; i < det->ids.size(); ++i) {
      const Eigen::Vector3d& p = p_T[static_cast<size_t>(det->ids[i])];
      o.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
      q.emplace_back(static_cast<float>(det->pixels[i].x()),
                     static_cast<float>(det->pixels[i].y()));
    }
    object.push_back(std::move(o));
    image.push_back(std::move(q));
    views.push_back(file.string());
  }
  if (!missed.empty()) {
    std::cerr << fmt::format("pmcal: board not found in {} of {} images, skipped:\n", missed.size(),
                             opt.images.size());
    for (const std::string& m : missed) std::cerr << "  " << m << '\n';
  }
  PMCAL_THROW_UNLESS(views.size() >= 3, InputError,
                     "board '{}' found in {} usable images; camera calibration needs at least 3",
                     spec.text(), views.size());

  int flags = 0;
  if (opt.fix_k3) flags |= cv::CALIB_FIX_K3;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12);
  cv::Mat K, D, sd_intrinsics, sd_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<cv::Point3f> new_object;
  cv::Mat sd_object;
  double rms = 0;
  try {
    if (opt.release_object) {
      // The board's geometry identified with the camera (Strobl and Hirzinger's method):
      // corner (0, 0) and the last corner of the first row stay fixed, setting the scale.
      rms = cv::calibrateCameraRO(
          object, image, size,
          spec.type == BoardSpec::Type::kChessboard ? spec.cols - 1 : spec.cols - 2, K, D, rvecs,
          tvecs, new_object, sd_intrinsics, sd_extrinsics, sd_object, per_view, flags, criteria);
    } else {
      rms = cv::calibrateCamera(object, image, size, K, D, rvecs, tvecs, sd_intrinsics,
                                sd_extrinsics, per_view, flags, criteria);
    }
  } catch (const cv::Exception& e) {
    throw NumericalError(fmt::format("camera calibration failed: {}", e.err));
  }
  PMCAL_THROW_UNLESS(std::isfinite(rms) && cv::checkRange(K) && cv::checkRange(D), NumericalError,
                     "camera calibration gave a non-finite result (rms {})", rms);

  CameraModel camera;
  camera.width = size.width;
  camera.height = size.height;
  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) camera.K(r, c) = K.at<double>(r, c);
  const cv::Mat d = D.reshape(1, static_cast<int>(D.total()));
  camera.distortion.resize(d.rows);
  for (int i = 0; i < d.rows; ++i) camera.distortion[i] = d.at<double>(i);

  CameraCalibrationStats stats;
  stats.rms_px = rms;
  stats.views = views;
  stats.board = spec.text();
  for (int i = 0; i < static_cast<int>(per_view.total()); ++i)
    stats.per_view_rms_px.push_back(per_view.at<double>(i));
  const int n_sd = std::min(static_cast<int>(sd_intrinsics.total()),
                            4 + static_cast<int>(camera.distortion.size()));
  stats.intrinsics_sd.resize(n_sd);
  for (int i = 0; i < n_sd; ++i) stats.intrinsics_sd[i] = sd_intrinsics.at<double>(i);
  for (const cv::Point3f& p : new_object) stats.board_points_T.emplace_back(p.x, p.y, p.z);
  sd_object.convertTo(sd_object, CV_64F);
  for (int i = 0; i + 2 < static_cast<int>(sd_object.total()); i += 3)
    stats.board_points_sd.emplace_back(sd_object.at<double>(i), sd_object.at<double>(i + 1),
                                       sd_object.at<double>(i + 2));
  write_camera(opt.output, camera, &stats);

  auto sd = [&](int i) { return i < n_sd ? stats.intrinsics_sd[i] : NAN; };
  if (opt.json) {
    nlohmann::json out;
    out["output"] = opt.output.string();
    out["rms_px"] = rms;
    out["views"] = nlohmann::json::array();
    for (size_t i = 0; i < views.size(); ++i)
      out["views"].push_back({{"image", views[i]}, {"rms_px", stats.per_view_rms_px[i]}});
    out["not_found"] = missed;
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
  std::cout << fmt::format("camera: {} x {} px, {} views, rms reprojection error {:.4f} px\n",
                           size.width, size.height, views.size(), rms);
  for (size_t i = 0; i < views.size(); ++i)
    std::cout << fmt::format("  {:8.4f} px  {}\n", stats.per_view_rms_px[i], views[i]);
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
