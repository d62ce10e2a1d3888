// POV-Ray export and rendering of pmcal's scenes (povray.hpp). Geometry is written in the
// camera frame C with y negated (POV-Ray is left-handed, y up): p_P = S p_C, S = diag(1,-1,1).
#include "pmcal/vision/povray.hpp"

#include <fcntl.h>
#include <fmt/ranges.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"

namespace pmcal {

namespace fs = std::filesystem;

namespace {

/// A POV-Ray vector of a point or direction given in C.
std::string vec(const Eigen::Vector3d& p_C) {
  return fmt::format("<{}, {}, {}>", p_C.x(), -p_C.y(), p_C.z());
}

/// POV-Ray's `matrix` of the affine map p -> S (R p + t), applied to objects given in
/// their own frame (POV-Ray multiplies row vectors: x' = m00 x + m10 y + m20 z + t0).
std::string matrix(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Matrix3d M = R;
  M.row(1) *= -1.0;
  return fmt::format("matrix <{}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}>", M(0, 0), M(1, 0),
                     M(2, 0), M(0, 1), M(1, 1), M(2, 1), M(0, 2), M(1, 2), M(2, 2), t.x(), -t.y(),
                     t.z());
}

void check_camera(const CameraModel& camera) {
  PMCAL_THROW_UNLESS(camera.width > 0 && camera.height > 0, InputError,
                     "povray: camera image size {} x {} is not positive", camera.width,
                     camera.height);
  PMCAL_THROW_UNLESS(camera.distortion.size() == 0 || camera.distortion.isZero(0.0), InputError,
                     "povray: the camera has lens distortion ({}); POV-Ray's pinhole camera has "
                     "none: render with --engine pmcal, or undistort the camera",
                     fmt::join(camera.distortion.data(),
                               camera.distortion.data() + camera.distortion.size(), " "));
  PMCAL_THROW_UNLESS(camera.K(0, 1) == 0.0 && camera.K(1, 0) == 0.0 && camera.K(2, 0) == 0.0 &&
                         camera.K(2, 1) == 0.0 && camera.K(2, 2) == 1.0,
                     InputError,
                     "povray: the camera matrix has skew or is not [fx 0 cx; 0 fy cy; 0 0 1]");
  PMCAL_THROW_UNLESS(camera.K(0, 0) > 0.0 && camera.K(1, 1) > 0.0, InputError,
                     "povray: focal lengths fx {} and fy {} must be positive", camera.K(0, 0),
                     camera.K(1, 1));
}

/// The pinhole camera of CameraModel. POV-Ray's ray through screen point (x, y), x in
/// [0, W] from the left and y in [0, H] from the top, is direction + (x/W - 1/2) right +
/// (1/2 - y/H) up, and the centre of pixel column i is x = i + 1/2 (pmcal: pixel centres at
/// integers). So the normalised point (u - cx) / fx of column u needs
/// right = W / fx and direction_x = (W/2 - 1/2 - cx) / fx; likewise down the rows, negated.
std::string camera_block(const CameraModel& camera, const PovrayOptions& options,
                         const Eigen::Vector3d& focus_C) {
  const double W = camera.width, H = camera.height;
  const double fx = camera.K(0, 0), fy = camera.K(1, 1), cx = camera.K(0, 2), cy = camera.K(1, 2);
  const Eigen::Vector3d direction_C((W / 2 - 0.5 - cx) / fx, (H / 2 - 0.5 - cy) / fy, 1.0);
  std::string out = fmt::format(
      "camera {{\n  perspective\n  location <0, 0, 0>\n  direction {}\n  right <{}, 0, 0>\n"
      "  up <0, {}, 0>\n",
      vec(direction_C), W / fx, H / fy);
  if (options.aperture > 0.0)
    out += fmt::format("  aperture {}\n  blur_samples {}\n  focal_point {}\n  confidence 0.95\n",
                       options.aperture, options.blur_samples, vec(focus_C));
  return out + "}\n";
}

/// Rods: polished metal cylinders, A to B (the truth's axis, radius).
std::string rods_block(const std::vector<RodTruth>& rods, PovrayOptions::RodFinish finish) {
  std::string out = "#declare RodTexture = texture {\n  pigment { rgb 0.75 }\n";
  switch (finish) {
    case PovrayOptions::RodFinish::kMetal:
      out +=
          "  finish { ambient 0.08 diffuse 0.55 brilliance 2 specular 0.9 roughness 0.004 "
          "metallic\n           reflection { 0.18 metallic } }\n";
      break;
    case PovrayOptions::RodFinish::kMatte:
      out += "  finish { ambient 0.1 diffuse 0.8 }\n";
      break;
    case PovrayOptions::RodFinish::kFlat:  // self-lit, uniform: exact limb edges
      out += "  finish { ambient 1 diffuse 0 }\n";
      break;
  }
  out += "}\n";
  for (const RodTruth& rod : rods)
    out += fmt::format("cylinder {{ {}, {}, {} texture {{ RodTexture }} }}\n", vec(rod.A_C),
                       vec(rod.B_C), rod.radius);
  return out;
}

/// The board: its printed face, the plane z_T = 0 over the texture's extent from
/// top_left_T(), as a polygon with an image_map (row 0 at the top, y_T growing down the
/// rows: board_image()'s texel (i, j) covers top_left + [i, i+1] x [j, j+1] / ppm), and a
/// 5 mm grey plate just behind it.
std::string board_block(const BoardSpec& board, const Eigen::Isometry3d& X_CT,
                        const std::string& texture_file, const cv::Size& texels, double ppm) {
  const Eigen::Vector2d lo = board.top_left_T();
  const Eigen::Vector2d ext(texels.width / ppm, texels.height / ppm);
  const Eigen::Vector2d hi = lo + ext;
  const std::string place = matrix(X_CT.linear(), X_CT.translation());
  return fmt::format(
      "polygon {{ 5, <{0}, {1}, 0>, <{2}, {1}, 0>, <{2}, {3}, 0>, <{0}, {3}, 0>, <{0}, {1}, 0>\n"
      "  texture {{\n"
      "    pigment {{ image_map {{ png \"{4}\" gamma 1.0 once }}\n"
      "              scale <{5}, {6}, 1> translate <{0}, {3}, 0> }}\n"
      "    finish {{ ambient 0.04 diffuse 0.8 specular 0.03 roughness 0.05 }}\n"
      "  }}\n  {7}\n}}\n"
      "box {{ <{0}, {1}, 1e-4>, <{2}, {3}, 0.005> pigment {{ rgb 0.35 }}\n"
      "  finish {{ ambient 0.04 diffuse 0.7 }} {7} }}\n",
      lo.x(), lo.y(), hi.x(), hi.y(), texture_file, ext.x(), -ext.y(), place);
}

/// The floor: a plane behind everything the camera sees of the scene, normal n_C (toward
/// the camera), at n_C . p = d, textured; clutter boxes on it, none reaching the scene.
std::string room_block(const CameraModel& camera, const Eigen::Vector3d& n_C, double d,
                       double clearance, const PovrayOptions& options, std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x51ed270b27a4c3f1ULL);
  const auto uniform = [&rng](double a, double b) {
    return a + (b - a) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  };
  // A frame F on the floor: z_F = n_C, x_F, y_F in the plane.
  Eigen::Vector3d x_F = n_C.unitOrthogonal();
  const Eigen::Vector3d y_F = n_C.cross(x_F);
  Eigen::Matrix3d R_CF;
  R_CF << x_F, y_F, n_C;
  std::string out = fmt::format(
      "plane {{ z, 0\n  texture {{\n"
      "    pigment {{ checker rgb {:.3f} rgb {:.3f} scale {:.3f} }}\n"
      "    finish {{ ambient 0.05 diffuse 0.75 specular 0.2 roughness 0.02 }}\n"
      "  }}\n  texture {{ pigment {{ granite color_map {{ [0 rgbt <0.02,0.02,0.02,0.5>] [1 rgbt "
      "<0.3,0.3,0.3,0.9>] }} scale 0.4 }} }}\n"
      "  rotate <0, 0, {:.2f}> {}\n}}\n",
      uniform(0.035, 0.05), uniform(0.07, 0.1), uniform(0.3, 0.6), uniform(0, 90),
      matrix(R_CF, d * n_C));
  if (!options.clutter) return out;
  // (No checker pattern: a chessboard-like box would be a false board.)
  const char* patterns[] = {"bozo",       "wood",    "agate",  "marble", "brick rgb 0.03 rgb 0.3",
                            "gradient x", "spotted", "granite"};
  const double z_top = std::max(0.02, clearance - 0.05);
  for (int k = 0; k < 24; ++k) {
    // Where a random pixel's ray meets the floor.
    const Eigen::Vector3d ray(
        (uniform(-0.1, 1.1) * camera.width - camera.K(0, 2)) / camera.K(0, 0),
        (uniform(-0.1, 1.1) * camera.height - camera.K(1, 2)) / camera.K(1, 1), 1.0);
    const double t = d / n_C.dot(ray);
    if (!(t > 0.0)) continue;
    const Eigen::Vector3d p_F = R_CF.transpose() * (t * ray - d * n_C);
    const double sx = uniform(0.08, 0.6), sy = uniform(0.08, 0.6), h = uniform(0.02, z_top);
    const std::string pattern = patterns[rng() % std::size(patterns)];
    const bool mapped = pattern.find("rgb") == std::string::npos;
    out += fmt::format(
        "box {{ <{:.4f}, {:.4f}, 0>, <{:.4f}, {:.4f}, {:.4f}>\n"
        "  texture {{ pigment {{ {}{} scale {:.3f} }}\n"
        "    finish {{ ambient 0.05 diffuse 0.7 specular {:.2f} roughness 0.02 }} }}\n"
        "  rotate <0, 0, {:.1f}> translate <{:.4f}, {:.4f}, 0> {}\n}}\n",
        -sx / 2, -sy / 2, sx / 2, sy / 2, h, pattern,
        mapped ? fmt::format(" color_map {{ [0 rgb {:.3f}] [1 rgb {:.3f}] }}", uniform(0.01, 0.08),
                             uniform(0.1, 0.5))
               : std::string(),
        uniform(0.03, 0.2), uniform(0.0, 0.6), uniform(0, 180), p_F.x(), p_F.y(),
        matrix(R_CF, d * n_C));
  }
  return out;
}

/// A round area light above and beside the camera (soft shadows), and a weak fill light.
std::string light_block(const Eigen::Vector3d& up_C, double scale, const PovrayOptions& options,
                        std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x2545f4914f6cdd1dULL);
  const auto uniform = [&rng](double a, double b) {
    return a + (b - a) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  };
  const Eigen::Vector3d side = up_C.unitOrthogonal();
  const Eigen::Vector3d p_C = scale * (uniform(0.3, 0.6) * up_C + uniform(-0.5, 0.5) * side +
                                       uniform(-0.4, 0.4) * up_C.cross(side));
  const Eigen::Vector3d a = options.light_size * side, b = options.light_size * up_C.cross(side);
  const int n = std::max(2, options.light_samples);
  return fmt::format(
      "light_source {{ {} rgb 1.25\n  area_light {}, {}, {}, {} adaptive 0 circular orient\n"
      "  fade_distance {:.3f} fade_power 1 }}\n"
      "light_source {{ <0, 0, 0> rgb 0.25 shadowless }}\n",
      vec(p_C), vec(a), vec(b), n, n, scale);
}

/// The board texture's resolution: about 8 texels per pixel where the board is nearest
/// (so that POV-Ray's nearest-texel lookup is exact to a fraction of a pixel), whole
/// texels per square, at most 4096 texels along the board.
double texture_resolution(const Scene& scene, const Rendering& truth) {
  const double f = std::max(scene.camera.K(0, 0), scene.camera.K(1, 1));
  double z_min = 10.0;
  const Eigen::Vector2d lo = scene.board.top_left_T(), size = scene.board.size();
  for (const Eigen::Vector2d& c :
       {lo, Eigen::Vector2d(lo + size), Eigen::Vector2d(lo.x() + size.x(), lo.y()),
        Eigen::Vector2d(lo.x(), lo.y() + size.y())})
    z_min = std::min(z_min, (truth.X_CT * Eigen::Vector3d(c.x(), c.y(), 0.0)).z());
  double ppm = 8.0 * f / std::max(z_min, 0.05);
  ppm = std::clamp(ppm, 500.0, 4096.0 / size.maxCoeff());
  return std::max(1.0, std::ceil(scene.board.square * ppm)) / scene.board.square;
}

}  // namespace

std::string povray_source(const Scene& scene, const Rendering& truth, const PovrayOptions& options,
                          const std::string& texture_file, double texture_ppm, std::uint64_t seed) {
  check_camera(scene.camera);
  // What the camera sees of the scene: the rod ends and the board's corners.
  std::vector<Eigen::Vector3d> points;
  for (const RodTruth& rod : truth.rods) points.insert(points.end(), {rod.A_C, rod.B_C});
  const Eigen::Vector2d lo = scene.board.top_left_T(), size = scene.board.size();
  for (int k = 0; k < 4; ++k)
    points.push_back(truth.X_CT * Eigen::Vector3d(lo.x() + (k % 2) * size.x(),
                                                  lo.y() + (k / 2) * size.y(), 0.0));
  // The floor: normal to the base's z axis, on the far side of the scene from the camera
  // (for the built-in scenes, under the robot); for a board alone, normal to the view.
  Eigen::Vector3d n_C = truth.rods.empty() ? Eigen::Vector3d(0, 0, -1)
                                           : Eigen::Vector3d(scene.setup.X_CB.linear().col(2));
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centre += p / points.size();
  if (n_C.dot(centre) > 0.0) n_C = -n_C;
  double nearest = 0.0;  // the floor-side extreme of the scene, along n_C
  for (const Eigen::Vector3d& p : points) nearest = std::min(nearest, n_C.dot(p));
  const double clearance = 0.15 + 0.25 * centre.norm();
  const double d = nearest - clearance;

  std::string out =
      "// pmcal scene for POV-Ray 3.7 (docs/rendering.md, \"POV-Ray\"): camera frame C with y "
      "negated.\n#version 3.7;\n"
      "global_settings { assumed_gamma 1.0 max_trace_level 6 ambient_light rgb 1 }\n"
      "background { rgb 0.05 }\n";
  const Eigen::Vector3d board_centre_C =
      truth.X_CT * Eigen::Vector3d(lo.x() + size.x() / 2, lo.y() + size.y() / 2, 0.0);
  out += camera_block(scene.camera, options, board_centre_C);
  out += light_block(n_C, centre.norm(), options, seed);
  out += rods_block(truth.rods, options.rod_finish);
  const int w = static_cast<int>(std::lround(size.x() * texture_ppm));
  const int h = static_cast<int>(std::lround(size.y() * texture_ppm));
  out += board_block(scene.board, truth.X_CT, texture_file, cv::Size(w, h), texture_ppm);
  out += room_block(scene.camera, n_C, d, clearance, options, seed);
  return out;
}

Rendering povray_truth(const Scene& scene, const RenderOptions& options) {
  RenderOptions truth_only = options;  // the image is not used: make it cheap
  truth_only.supersampling = 1;
  truth_only.blur_sigma_px = 0.0;
  truth_only.noise_sd = 0.0;
  truth_only.realism = Realism::kPlain;  // no bodies: the POV-Ray scene has none to hide rods
  return render(scene, truth_only);
}

Rendering write_povray_scene(const Scene& scene, const RenderOptions& render_options,
                             const PovrayOptions& options, const fs::path& pov_file) {
  check_camera(scene.camera);
  Rendering truth = povray_truth(scene, render_options);
  const double ppm = texture_resolution(scene, truth);
  const cv::Mat texture = board_image(scene.board, ppm);
  const std::string texture_file = pov_file.stem().string() + "_board.png";
  std::vector<std::uint8_t> png;
  PMCAL_THROW_UNLESS(cv::imencode(".png", texture, png), InputError,
                     "povray: could not encode the board texture of '{}'", scene.board.text());
  write_file_atomically(pov_file.parent_path() / texture_file,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  write_file_atomically(
      pov_file, povray_source(scene, truth, options, texture_file, ppm, render_options.seed));
  truth.image.release();
  return truth;
}

fs::path find_povray(const PovrayOptions& options) {
  std::string name = options.executable;
  if (name.empty()) {
    const char* env = std::getenv("PMCAL_POVRAY");
    name = env && *env ? env : "povray";
  }
  if (name.find('/') != std::string::npos)
    return ::access(name.c_str(), X_OK) == 0 ? fs::path(name) : fs::path();
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

namespace {

/// Runs `argv` in `dir` with stdout and stderr to `log`; the exit status (128 + signal).
int run_in(const fs::path& dir, const std::vector<std::string>& argv, const fs::path& log) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  PMCAL_THROW_UNLESS(pid >= 0, InputError, "povray: could not start a process");
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    if (::chdir(dir.c_str()) == 0) ::execv(args[0], args.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// povray's first error line in its log (else its last line).
std::string first_error(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find("rror") != std::string::npos) return line;
    if (!line.empty() && line.find("user configuration file") == std::string::npos) last = line;
  }
  return last.empty() ? "(no output)" : last;
}

}  // namespace

cv::Mat run_povray(const fs::path& pov_file, int width, int height, const PovrayOptions& options,
                   const std::string& what) {
  const fs::path exe = find_povray(options);
  PMCAL_THROW_UNLESS(!exe.empty(), InputError,
                     "{}: povray not found (install the Debian package `povray`, or name the "
                     "program in PMCAL_POVRAY)",
                     what);
  PMCAL_THROW_UNLESS(options.antialias_depth >= 1 && options.antialias_depth <= 4, InputError,
                     "{}: povray antialias depth {} is not in [1, 4]", what,
                     options.antialias_depth);
  const fs::path dir = fs::absolute(pov_file).parent_path();
  const std::string stem = pov_file.stem().string();
  const std::string image = stem + "_povray.png";
  const fs::path log = dir / (stem + "_povray.log");
  std::vector<std::string> argv = {exe.string(),
                                   "-D",
                                   "-V",
                                   "+Q9",
                                   "+FN16",
                                   fmt::format("+W{}", width),
                                   fmt::format("+H{}", height),
                                   fmt::format("+WT{}", std::max(1, options.threads)),
                                   "+I" + pov_file.filename().string(),
                                   "+O" + image};
  if (options.linear_output) argv.push_back("File_Gamma=1.0");
  if (options.antialias_depth > 1)
    argv.insert(argv.end(), {fmt::format("+A{}", options.antialias_threshold), "+AM2",
                             fmt::format("+R{}", options.antialias_depth)});
  fs::remove(dir / image);
  const int status = run_in(dir, argv, log);
  PMCAL_THROW_UNLESS(status == 0, InputError, "{}: povray exited with status {}: {} (log: {})",
                     what, status, first_error(log), log.string());
  cv::Mat out = cv::imread((dir / image).string(), cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  PMCAL_THROW_UNLESS(!out.empty() && out.cols == width && out.rows == height, InputError,
                     "{}: povray wrote no {} x {} image {} ({})", what, width, height,
                     (dir / image).string(), first_error(log));
  if (out.depth() == CV_16U)
    out.convertTo(out, CV_32F, 1.0 / 257.0);
  else
    out.convertTo(out, CV_32F);
  fs::remove(dir / image);
  fs::remove(log);
  fs::remove(dir / (stem + "_povray.pov-state"));  // povray's state, to continue a render
  return out;
}

Rendering render_povray(const Scene& scene, const RenderOptions& render_options,
                        const PovrayOptions& options, const fs::path& work_dir,
                        const std::string& name) {
  fs::create_directories(work_dir);
  const fs::path pov_file = work_dir / (name + ".pov");
  Rendering out = write_povray_scene(scene, render_options, options, pov_file);
  cv::Mat image = run_povray(pov_file, scene.camera.width, scene.camera.height, options,
                             fmt::format("image '{}'", name));
  // Optics and sensor as render(): blur, noise (from the seed), 8 bits.
  if (render_options.blur_sigma_px > 0.0)
    cv::GaussianBlur(image, image, cv::Size(0, 0), render_options.blur_sigma_px,
                     render_options.blur_sigma_px, cv::BORDER_REPLICATE);
  if (render_options.noise_sd > 0.0) {
    cv::Mat noise(image.size(), CV_32FC1);
    cv::RNG rng(render_options.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, render_options.noise_sd);
    image += noise;
  }
  image.convertTo(out.image, CV_8UC1);
  return out;
}

}  // namespace pmcal
