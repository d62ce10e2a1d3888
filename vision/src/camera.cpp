#include "pmcal/vision/camera.hpp"

#include <set>
#include <sstream>

#include <Eigen/LU>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"

namespace pmcal {

namespace {

/// OpenCV's distortion of a normalised point (k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 tau_x tau_y,
/// the missing ones zero), tilted-sensor projection included.
Eigen::Vector2d distort(const Eigen::VectorXd& d, const Eigen::Vector2d& p) {
  double k[14] = {0};
  for (int i = 0; i < d.size() && i < 14; ++i) k[i] = d[i];
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial =
      (1 + k[0] * r2 + k[1] * r4 + k[4] * r6) / (1 + k[5] * r2 + k[6] * r4 + k[7] * r6);
  double xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x) + k[8] * r2 + k[9] * r4;
  double yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y + k[10] * r2 + k[11] * r4;
  if (k[12] != 0.0 || k[13] != 0.0) {
    // The sensor plane tilted by tau_x about x, then tau_y about y; the image is
    // projected onto it along the optical axis (OpenCV's computeTiltProjectionMatrix).
    const double cx = std::cos(k[12]), sx = std::sin(k[12]);
    const double cy = std::cos(k[13]), sy = std::sin(k[13]);
    Eigen::Matrix3d R_x, R_y;
    R_x << 1, 0, 0, 0, cx, sx, 0, -sx, cx;
    R_y << cy, 0, -sy, 0, 1, 0, sy, 0, cy;
    const Eigen::Matrix3d R = R_y * R_x;
    Eigen::Matrix3d P;
    P << R(2, 2), 0, -R(0, 2), 0, R(2, 2), -R(1, 2), 0, 0, 1;
    const Eigen::Vector3d t = P * R * Eigen::Vector3d(xd, yd, 1.0);
    const double w = t.z() != 0.0 ? 1.0 / t.z() : 1.0;
    xd = w * t.x();
    yd = w * t.y();
  }
  return {xd, yd};
}

void check_distortion_size(const Eigen::VectorXd& d) {
  const auto n = d.size();
  PMCAL_THROW_UNLESS(n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14, InputError,
                     "camera: {} distortion coefficients; OpenCV's model has 4, 5, 8, 12 or 14", n);
}

}  // namespace

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& p_C) const {
  if (!(p_C.z() > 0.0)) return std::nullopt;
  return pixel(p_C.head<2>() / p_C.z());
}

Eigen::Vector2d CameraModel::pixel(const Eigen::Vector2d& normalised) const {
  const Eigen::Vector2d xd = distortion.size() ? distort(distortion, normalised) : normalised;
  return (K * Eigen::Vector3d(xd.x(), xd.y(), 1.0)).head<2>();
}

Eigen::Vector2d CameraModel::normalised(const Eigen::Vector2d& px) const {
  const Eigen::Vector3d h = K.inverse() * Eigen::Vector3d(px.x(), px.y(), 1.0);
  const Eigen::Vector2d xd = h.head<2>() / h.z();
  if (distortion.size() == 0 || distortion.isZero(0.0)) return xd;
  // Newton on pixel(x) = px from the distorted point, with a central-difference
  // Jacobian; the residual is exact, so the fixed point is pixel()'s exact inverse.
  Eigen::Vector2d x = xd;
  double best = (pixel(x) - px).norm();
  Eigen::Vector2d best_x = x;
  for (int it = 0; it < 50 && best > 1e-12; ++it) {
    Eigen::Matrix2d J;
    const double h_step = 1e-7 * std::max(1.0, x.norm());
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d dx = Eigen::Vector2d::Zero();
      dx[j] = h_step;
      J.col(j) = (pixel(x + dx) - pixel(x - dx)) / (2 * h_step);
    }
    const Eigen::Vector2d step = J.lu().solve(pixel(x) - px);
    if (!step.allFinite()) break;
    x -= step;
    const double r = (pixel(x) - px).norm();
    if (!(r < best)) {
      if (!(r <= best * 1.5)) break;  // diverging: keep the best found
    } else {
      best = r;
      best_x = x;
    }
  }
  return best_x;
}

CameraModel paper_camera() {
  CameraModel c;
  c.width = 1024;
  c.height = 768;
  const double f = 3.6e-3 / 4.65e-6;
  c.K << f, 0, (c.width - 1) / 2.0, 0, f, (c.height - 1) / 2.0, 0, 0, 1;
  return c;
}

namespace {

/// cv::FileStorage keeps both entries of a key given twice and reads the first: refuse.
/// The depth is bounded by read_structured_file's scan.
void check_unique_names(const cv::FileNode& node, const std::filesystem::path& file,
                        const std::string& path) {
  if (!node.isMap() && !node.isSeq()) return;
  std::set<std::string> names;
  int index = 0;
  for (auto it = node.begin(); it != node.end(); ++it, ++index) {
    const cv::FileNode child = *it;
    std::string where = path;
    if (node.isMap()) {
      const std::string name = child.name();
      PMCAL_THROW_UNLESS(names.insert(name).second, InputError,
                         "'{}': key '{}' appears twice in {}; a key may appear once",
                         file.string(), name, path.empty() ? "the top-level map" : "'" + path + "'");
      where = path.empty() ? name : path + "." + name;
    } else {
      where = fmt::format("{}[{}]", path, index);
    }
    check_unique_names(child, file, where);
  }
}

}  // namespace

// Bounds on a camera file's values (docs/formats.md, "Limits and refusals").
constexpr int kMaxImageSide = 65536;  // px
constexpr double kMaxFocalPx = 1e7;

// A function-try-block: FileStorage asserts (cv::Exception) where a node is not of the kind
// asked for, e.g. fs[field] on a file whose top level is not a map, and throws
// std::length_error on some mangled keys.
CameraModel read_camera(const std::filesystem::path& file) try {
  const std::string text = read_structured_file(file, TextFormat::kYaml, "camera file");
  // OpenCV's YAML reader loops forever on some text after a document start ("--- %:1"
  // followed by a list) and crashes on control bytes (both found by fuzz_camera); it
  // writes text only, and "---" alone on its line.
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    PMCAL_THROW_UNLESS(c >= 0x20 || c == '\t' || c == '\n' || c == '\r', InputError,
                       "'{}': byte {} is a control character (0x{:02x}); a camera file is text",
                       file.string(), i, c);
  }
  {
    std::istringstream lines(text);
    std::string line;
    for (int number = 1; std::getline(lines, line); ++number)
      PMCAL_THROW_UNLESS(line.rfind("---", 0) != 0 ||
                             line.find_first_not_of(" \t\r", 3) == std::string::npos,
                         InputError, "'{}':{}: the document start '---' must stand alone on its line",
                         file.string(), number);
  }
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("'{}': not an OpenCV YAML file: {}", file.string(), e.err));
  }
  PMCAL_THROW_UNLESS(fs.isOpened(), InputError, "'{}': not an OpenCV YAML file", file.string());
  check_unique_names(fs.root(), file, "");
  CameraModel camera;
  auto read_mat = [&](const char* field) {
    const cv::FileNode node = fs[field];
    PMCAL_THROW_UNLESS(!node.empty() && !node.isNone(), InputError, "'{}': field '{}' is missing",
                       file.string(), field);
    // FileStorage allocates the rows x cols a matrix declares before it reads the data.
    for (const char* dim : {"rows", "cols"}) {
      const cv::FileNode n = node.isMap() ? node[dim] : cv::FileNode();
      PMCAL_THROW_UNLESS(n.empty() || (n.isInt() && int(n) >= 0 && int(n) <= 64), InputError,
                         "'{}': field '{}': '{}' must be an integer from 0 to 64", file.string(),
                         field, dim);
    }
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception& e) {
      throw InputError(
          fmt::format("'{}': field '{}' is not an OpenCV matrix: {}", file.string(), field, e.err));
    }
    PMCAL_THROW_UNLESS(!m.empty() && m.channels() == 1, InputError,
                       "'{}': field '{}' is not an OpenCV matrix (!!opencv-matrix)", file.string(),
                       field);
    m.convertTo(m, CV_64F);
    PMCAL_THROW_UNLESS(cv::checkRange(m), InputError, "'{}': field '{}' has non-finite values",
                       file.string(), field);
    return m;
  };
  auto read_int = [&](const char* field) {
    const cv::FileNode node = fs[field];
    PMCAL_THROW_UNLESS(!node.empty() && node.isInt(), InputError,
                       "'{}': field '{}' is missing or not an integer", file.string(), field);
    const int v = static_cast<int>(node);
    PMCAL_THROW_UNLESS(v > 0 && v <= kMaxImageSide, InputError,
                       "'{}': field '{}' is {}, must be in [1, {}] pixels", file.string(), field, v,
                       kMaxImageSide);
    return v;
  };
  camera.width = read_int("image_width");
  camera.height = read_int("image_height");
  const cv::Mat K = read_mat("camera_matrix");
  PMCAL_THROW_UNLESS(K.rows == 3 && K.cols == 3, InputError,
                     "'{}': field 'camera_matrix' is {}x{}, must be 3x3", file.string(), K.rows,
                     K.cols);
  cv::cv2eigen(K, camera.K);
  PMCAL_THROW_UNLESS(camera.K(0, 0) > 0 && camera.K(1, 1) > 0 && camera.K(2, 0) == 0 &&
                         camera.K(2, 1) == 0 && camera.K(2, 2) == 1 && camera.K(1, 0) == 0,
                     InputError,
                     "'{}': field 'camera_matrix' must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy "
                     "> 0; got fx {} fy {}",
                     file.string(), camera.K(0, 0), camera.K(1, 1));
  PMCAL_THROW_UNLESS(camera.K(0, 0) <= kMaxFocalPx && camera.K(1, 1) <= kMaxFocalPx, InputError,
                     "'{}': field 'camera_matrix': fx {} and fy {} px must be at most {} px",
                     file.string(), camera.K(0, 0), camera.K(1, 1), kMaxFocalPx);
  const cv::FileNode dnode = fs["distortion_coefficients"];
  if (!dnode.empty() && !dnode.isNone()) {
    const cv::Mat d = read_mat("distortion_coefficients");
    PMCAL_THROW_UNLESS(d.rows == 1 || d.cols == 1, InputError,
                       "'{}': field 'distortion_coefficients' is {}x{}, must be a vector",
                       file.string(), d.rows, d.cols);
    const cv::Mat col = d.reshape(1, static_cast<int>(d.total()));
    cv::cv2eigen(col, camera.distortion);
    try {
      check_distortion_size(camera.distortion);
    } catch (const InputError& e) {
      throw InputError(
          fmt::format("'{}': field 'distortion_coefficients': {}", file.string(), e.what()));
    }
  } else {
    throw InputError(
        fmt::format("'{}': field 'distortion_coefficients' is missing", file.string()));
  }
  return camera;
} catch (const Error&) {
  throw;
} catch (const cv::Exception& e) {
  throw InputError(fmt::format("'{}': not an OpenCV camera file: {}", file.string(), e.err));
} catch (const std::exception& e) {  // std::length_error from FileStorage on a mangled key
  throw InputError(fmt::format("'{}': not an OpenCV camera file: {}", file.string(), e.what()));
}

void write_camera(const std::filesystem::path& file, const CameraModel& camera,
                  const CameraCalibrationStats* stats) {
  check_distortion_size(camera.distortion);
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << camera.width;
  fs << "image_height" << camera.height;
  cv::Mat K;
  cv::eigen2cv(camera.K, K);
  fs << "camera_matrix" << K;
  Eigen::VectorXd d = camera.distortion.size() ? camera.distortion : Eigen::VectorXd::Zero(5);
  cv::Mat D;
  cv::eigen2cv(Eigen::RowVectorXd(d.transpose()), D);
  fs << "distortion_coefficients" << D;
  if (stats) {
    fs << "avg_reprojection_error" << stats->rms_px;
    fs << "per_view_reprojection_errors" << cv::Mat(stats->per_view_rms_px, true);
    if (stats->intrinsics_sd.size()) {
      cv::Mat sd;
      cv::eigen2cv(stats->intrinsics_sd, sd);
      fs << "intrinsics_std_deviations" << sd;
    }
    fs << "view_names"
       << "[";
    for (const std::string& v : stats->views) fs << v;
    fs << "]";
    if (!stats->board.empty()) fs << "board" << stats->board;
    auto write_points = [&](const char* field, const std::vector<Eigen::Vector3d>& p) {
      if (p.empty()) return;
      cv::Mat m(static_cast<int>(p.size()), 3, CV_64F);
      for (int i = 0; i < m.rows; ++i)
        for (int j = 0; j < 3; ++j) m.at<double>(i, j) = p[static_cast<size_t>(i)][j];
      fs << field << m;
    };
    write_points("board_points", stats->board_points_T);
    write_points("board_points_std_deviations", stats->board_points_sd);
  }
  write_file_atomically(file, fs.releaseAndGetString());
}

}  // namespace pmcal
