// pmcal render: synthetic images of a scene file, with their ground truth (docs/rendering.md).
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "pmcal/core/csv.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/vision/povray.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"

namespace pmcal::cli {

namespace {

namespace fs = std::filesystem;

struct RenderCommandOptions {
  fs::path scene;
  fs::path out;
  bool overlay_truth = false;
  std::string engine = "pmcal";  ///< or "povray"
  PovrayOptions povray;
  bool keep_pov = false;
};

void write_png(const fs::path& file, const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  PMCAL_THROW_UNLESS(cv::imencode(".png", image, bytes), InputError, "{}: could not encode PNG",
                     file.string());
  write_file_atomically(
      file, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

/// The image with the true limb lines (green, h1; red, h2) and board corners (blue).
cv::Mat overlay(const Rendering& r, const CameraModel& camera) {
  cv::Mat colour;
  cv::cvtColor(r.image, colour, cv::COLOR_GRAY2BGR);
  constexpr int kShift = 4;  // sub-pixel drawing
  const auto point = [](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x() * (1 << kShift))),
                     static_cast<int>(std::lround(p.y() * (1 << kShift))));
  };
  for (const RodTruth& rod : r.rods) {
    for (int j = 0; j < 2; ++j) {
      const Eigen::Vector3d& h = j == 0 ? rod.h1_C : rod.h2_C;
      std::vector<cv::Point> line;
      for (int k = 0; k <= 32; ++k) {
        const Eigen::Vector3d p = rod.A_C + (rod.B_C - rod.A_C) * (k / 32.0);
        if (p.z() <= 1e-3) continue;
        Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
        n -= (h.dot(Eigen::Vector3d(n.x(), n.y(), 1.0)) / h.head<2>().squaredNorm()) * h.head<2>();
        const Eigen::Vector2d px = camera.pixel(n);
        if (px.allFinite() && px.cwiseAbs().maxCoeff() < 1e5) line.push_back(point(px));
      }
      if (line.size() > 1)
        cv::polylines(colour, line, false, j == 0 ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 230),
                      1, cv::LINE_AA, kShift);
    }
  }
  for (const Eigen::Vector2d& c : r.corner_pixels)
    if (c.allFinite())
      cv::circle(colour, point(c), 3 << kShift, cv::Scalar(230, 80, 0), 1, cv::LINE_AA, kShift);
  return colour;
}

std::string truth_rows(const std::string& image, const Rendering& r) {
  std::string out;
  const Eigen::AngleAxisd aa(r.X_CT.linear());
  const Eigen::Vector3d rv = aa.angle() * aa.axis(), t = r.X_CT.translation();
  const auto num = [](double v) { return format_double(v); };
  out += csv_line({image, "board", "", num(rv.x()), num(rv.y()), num(rv.z()), num(t.x()),
                   num(t.y()), num(t.z()), "", "", "", "", "", "", ""});
  for (const RodTruth& rod : r.rods)
    out += csv_line({image, "rod", std::to_string(rod.rod), "", "", "", "", "", "",
                     num(rod.u_C.x()), num(rod.u_C.y()), num(rod.u_C.z()), num(rod.m_C.x()),
                     num(rod.m_C.y()), num(rod.m_C.z()), num(rod.visible_fraction)});
  return out;
}

int run(const Globals& globals, const RenderCommandOptions& opt) {
  const SceneFile file = read_scene(opt.scene, globals.loader());
  const auto model = globals.loader().load_mechanism(file.mechanism);
  ParameterSet geometry = model->nominal();
  if (file.geometry_file) geometry.load_yaml(*file.geometry_file);
  for (const auto& [name, value] : file.parameters) {
    PMCAL_THROW_UNLESS(geometry.find(name).has_value(), InputError,
                       "{}: field 'parameters': mechanism '{}' has no parameter '{}'",
                       opt.scene.string(), file.mechanism, name);
    geometry.set_checked(name, value, fmt::format("{}: field 'parameters'", opt.scene.string()));
  }
  const Eigen::VectorXd& xi = geometry.values();

  // The configurations; without any, the reference pose (workspace box centre).
  std::vector<Eigen::VectorXd> joints = file.joints;
  if (joints.empty()) {
    const PoseBox box = model->workspace_box();
    joints.push_back(ikm_within_strokes(*model, geometry, (box.lower + box.upper) / 2));
  }
  // Everything is checked before the first file is written.
  for (std::size_t k = 0; k < joints.size(); ++k) {
    PMCAL_THROW_UNLESS(joints[k].size() == model->num_actuators(), InputError,
                       "{}: configuration {} has {} encoder values, mechanism '{}' has {}",
                       opt.scene.string(), k, joints[k].size(), file.mechanism,
                       model->num_actuators());
    try {
      check_strokes(*model, geometry.strokes(), joints[k]);
      model->dkm(xi, joints[k]);
    } catch (const WorkspaceError& e) {
      throw WorkspaceError(
          fmt::format("{}: configuration {}: {}", opt.scene.string(), k, e.what()));
    }
  }

  const bool povray = opt.engine == "povray";
  if (povray) {
    PMCAL_THROW_UNLESS(!find_povray(opt.povray).empty(), InputError,
                       "render --engine povray: povray not found (install the Debian package "
                       "`povray`, or name the program in PMCAL_POVRAY)");
    PMCAL_THROW_UNLESS(file.camera.distortion.size() == 0 || file.camera.distortion.isZero(0.0),
                       InputError,
                       "{}: render --engine povray: the camera has lens distortion, which "
                       "POV-Ray's pinhole camera cannot render (use --engine pmcal)",
                       opt.scene.string());
  }

  // Every file goes into a staging folder, put in place whole at the end.
  OutputTransaction tx(opt.out, {.what = "render folder", .marker = "truth.csv"});
  const fs::path& dir = tx.staging();
  // POV-Ray's scene files and textures: kept in DIR/povray with --keep-pov, else removed.
  const fs::path pov_dir = dir / (opt.keep_pov ? "povray" : ".povray-work");
  Scene scene;
  scene.model = model.get();
  scene.xi = xi;
  scene.setup.X_CB = file.X_BC.inverse();
  scene.setup.X_ET = file.X_ET;
  scene.camera = file.camera;
  scene.board = file.board;

  std::vector<std::string> joint_header = {"image", "set"};
  for (int i = 1; i <= model->num_actuators(); ++i) joint_header.push_back(fmt::format("q{}", i));
  std::string joints_csv = csv_line(joint_header);
  std::string truth =
      "# pmcal render ground truth (docs/rendering.md): board rows as board_poses.csv, rod "
      "rows as leg_lines.csv (docs/dataset.md)\n" +
      csv_line({"image", "object", "rod", "rx", "ry", "rz", "tx", "ty", "tz", "ux", "uy", "uz",
                "mx", "my", "mz", "visible_fraction"});
  for (std::size_t k = 0; k < joints.size(); ++k) {
    throw_if_interrupted();
    scene.q = joints[k];
    const Rendering r = povray ? render_povray(scene, file.render, opt.povray, pov_dir,
                                               fmt::format("{}", k))
                               : render(scene, file.render);
    const std::string image = fmt::format("{}.png", k);
    write_png(dir / image, r.image);
    if (opt.overlay_truth)
      write_png(dir / fmt::format("{}_truth.png", k), overlay(r, file.camera));
    std::vector<std::string> row = {image, "identification"};
    for (Eigen::Index i = 0; i < joints[k].size(); ++i) row.push_back(format_double(joints[k][i]));
    joints_csv += csv_line(row);
    truth += truth_rows(image, r);
  }
  if (povray && !opt.keep_pov) fs::remove_all(pov_dir);
  tx.write("joints.csv", joints_csv);
  tx.write("truth.csv", truth);
  tx.commit();
  std::cout << fmt::format("rendered {} image(s) to {}\n", joints.size(), opt.out.string());
  return 0;
}

}  // namespace

Action add_render_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<RenderCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render synthetic camera images of a scene file, with their ground truth");
  cmd->add_option("scene", opt->scene, "Scene file (docs/rendering.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", opt->out, "Output folder: <k>.png, joints.csv, truth.csv")
      ->required();
  cmd->add_flag("--overlay-truth", opt->overlay_truth,
                "Also write <k>_truth.png with the true limb lines and board corners drawn");
  cmd->add_option("--engine", opt->engine,
                  "Renderer: pmcal (its own, default) or povray (POV-Ray 3.7, docs/rendering.md)")
      ->check(CLI::IsMember({"pmcal", "povray"}));
  cmd->add_option("--focal-blur", opt->povray.aperture,
                  "povray: lens aperture in m for focal blur (focus on the board); 0: none")
      ->check(CLI::NonNegativeNumber & kFinite);
  cmd->add_option("--povray-threads", opt->povray.threads, "povray: render threads per image")
      ->check(CLI::Range(1, kMaxThreads));
  cmd->add_flag("--keep-pov", opt->keep_pov,
                "povray: keep the scene files (DIR/povray/<k>.pov and textures)");
  return [&globals, opt]() { return run(globals, *opt); };
}

}  // namespace pmcal::cli
