#include "pmcal/identification/dataset.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>

#include <ceres/rotation.h>
#include <fmt/ranges.h>
#include <Eigen/Eigenvalues>
#include <yaml-cpp/yaml.h>

#include "pmcal/core/csv.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/core/yaml.hpp"

namespace pmcal {

namespace fs = std::filesystem;

namespace {

constexpr const char* kManifest = "dataset.yaml";

/// fs::is_regular_file without its exception: a name the system refuses to look up (a
/// component over 255 bytes, a symlink loop) names no file, which the caller reports.
bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
const std::array<std::string, 6> kBoardSigmaColumns = {"sd_tx", "sd_ty", "sd_tz",
                                                       "sd_rx", "sd_ry", "sd_rz"};
const std::array<std::string, 6> kBoardAxes = {"tx", "ty", "tz", "rx", "ry", "rz"};
const std::array<std::string, 6> kRodAxes = {"ux", "uy", "uz", "mx", "my", "mz"};

/// The 21 covariance columns cov_<a>_<b>, upper triangle row by row.
std::vector<std::string> covariance_columns(const std::array<std::string, 6>& axes) {
  std::vector<std::string> names;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) names.push_back(fmt::format("cov_{}_{}", axes[i], axes[j]));
  return names;
}

/// dataset.yaml, with every file resolved against the dataset directory.
struct Manifest {
  std::string mechanism;
  fs::path geometry, joints, board_poses, leg_lines;
  std::optional<fs::path> camera;
  std::optional<fs::path> images;
  std::optional<std::string> board;
};

std::string at(const fs::path& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line < 0 ? file.string() : fmt::format("{}:{}", file.string(), mark.line + 1);
}

Manifest read_manifest(const fs::path& dir) {
  const fs::path file = dir / kManifest;
  PMCAL_THROW_UNLESS(is_file(file), InputError,
                     "'{}' is not a dataset directory: it has no {}", dir.string(), kManifest);
  YAML::Node doc;
  try {
    doc = load_yaml_file(file, "dataset file");
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}: not valid YAML: {}", file.string(), e.mark.line + 1, e.msg));
  }
  PMCAL_THROW_UNLESS(doc.IsMap(), InputError, "{}: expected a map with 'mechanism' and 'geometry'",
                     file.string());
  Manifest m;
  std::map<std::string, std::string> fields;
  static const std::set<std::string> kKnown = {"mechanism",   "geometry",  "camera", "joints",
                                               "board_poses", "leg_lines", "images", "board"};
  for (const auto& field : doc) {
    PMCAL_THROW_UNLESS(field.first.IsScalar(), InputError, "{}: a field name must be text",
                       at(file, field.first));
    const auto key = field.first.Scalar();
    PMCAL_THROW_UNLESS(kKnown.count(key), InputError,
                       "{}: unknown field '{}' (expected mechanism, geometry, camera, joints, "
                       "board_poses, leg_lines, images, board)",
                       at(file, field.first), key);
    PMCAL_THROW_UNLESS(field.second.IsScalar() && !field.second.Scalar().empty(), InputError,
                       "{}: field '{}' must be a name", at(file, field.second), key);
    fields[key] = field.second.Scalar();
  }
  for (const char* required : {"mechanism", "geometry"})
    PMCAL_THROW_UNLESS(fields.count(required), InputError, "{}: missing field '{}'",
                       file.string(), required);
  // Paths are relative to the dataset directory. A file that dataset.yaml names, or
  // that the dataset needs, must exist; the default observation files are optional.
  const auto file_of = [&](const std::string& key, const char* fallback, bool required) {
    const bool named = fields.count(key) > 0;
    const fs::path p = dir / (named ? fields[key] : std::string(fallback));
    PMCAL_THROW_UNLESS(!(named || required) || is_file(p), InputError,
                       "{}: {} file '{}' does not exist", file.string(), key, p.string());
    return p;
  };
  m.mechanism = fields["mechanism"];
  m.geometry = file_of("geometry", "", true);
  m.joints = file_of("joints", "joints.csv", true);
  m.board_poses = file_of("board_poses", "board_poses.csv", false);
  m.leg_lines = file_of("leg_lines", "leg_lines.csv", false);
  if (fields.count("camera")) m.camera = file_of("camera", "", true);
  if (fields.count("images")) {
    m.images = dir / fields["images"];
    PMCAL_THROW_UNLESS(is_dir(*m.images), InputError,
                       "{}: images directory '{}' does not exist", file.string(), m.images->string());
  }
  if (fields.count("board")) m.board = fields["board"];
  return m;
}

/// q1, q2, ... column index if `name` is one, else 0.
int q_index(const std::string& name) {
  if (name.size() < 2 || name[0] != 'q') return 0;
  int k = 0;
  for (std::size_t i = 1; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9' || k > 100000) return 0;
    k = 10 * k + (name[i] - '0');
  }
  return k;
}

void read_joints(const fs::path& file, int n, Dataset& data,
                 std::unordered_map<std::string, std::size_t>& by_image) {
  const CsvTable t = CsvTable::read(file);
  const std::size_t c_image = t.column("image"), c_set = t.column("set");
  std::vector<std::size_t> c_q;
  for (int i = 1; i <= n; ++i) c_q.push_back(t.column(fmt::format("q{}", i)));
  for (const auto& name : t.header())
    PMCAL_THROW_UNLESS(q_index(name) <= n, InputError,
                       "{}: column '{}' but the mechanism has {} actuators (expected q1..q{})",
                       t.source(), name, n, n);
  PMCAL_THROW_UNLESS(t.rows() > 0, InputError, "{}: no samples (the file has only a header)",
                     t.source());
  for (std::size_t row = 0; row < t.rows(); ++row) {
    Sample s;
    s.image = t.text(row, c_image);
    s.set = t.text(row, c_set);
    PMCAL_THROW_UNLESS(!s.image.empty(), InputError, "{}: empty 'image'", t.where(row));
    PMCAL_THROW_UNLESS(!s.set.empty(), InputError, "{}: empty 'set' for image '{}'",
                       t.where(row), s.image);
    const auto [it, fresh] = by_image.emplace(s.image, data.samples.size());
    PMCAL_THROW_UNLESS(fresh, InputError, "{}: duplicate image '{}' (already in row {})",
                       t.where(row), s.image, it->second + 1);
    s.q = t.numbers(row, c_q);
    data.samples.push_back(std::move(s));
    data.joint_lines.push_back(t.line(row));
  }
}

Sample& sample_of(const CsvTable& t, std::size_t row, std::size_t c_image, Dataset& data,
                  const std::unordered_map<std::string, std::size_t>& by_image) {
  const std::string& image = t.text(row, c_image);
  const auto it = by_image.find(image);
  PMCAL_THROW_UNLESS(it != by_image.end(), InputError,
                     "{}: image '{}' is not in the joint values file", t.where(row), image);
  return data.samples[it->second];
}

/// The covariance columns of a table: none, or all 21 (an InputError names a missing one).
std::optional<std::vector<std::size_t>> find_covariance(const CsvTable& t,
                                                        const std::array<std::string, 6>& axes) {
  const std::vector<std::string> names = covariance_columns(axes);
  for (const std::string& n : names)
    if (t.find_column(n)) return t.columns(names);
  return std::nullopt;
}

/// Row `row`'s covariance: nullopt when its cells are all empty; else symmetric positive
/// semi-definite with a positive diagonal, or an InputError naming the row.
std::optional<Matrix6d> covariance(const CsvTable& t, std::size_t row,
                                   const std::vector<std::size_t>& c) {
  Matrix6d C;
  int given = 0, k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j, ++k) {
      const std::optional<double> v = t.optional_number(row, c[static_cast<std::size_t>(k)]);
      given += v.has_value();
      C(i, j) = C(j, i) = v.value_or(0.0);
    }
  if (given == 0) return std::nullopt;
  PMCAL_THROW_UNLESS(given == 21, InputError,
                     "{}: the covariance (columns cov_*) must be given in full or left empty",
                     t.where(row));
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(C);
  const double top = eig.eigenvalues().cwiseAbs().maxCoeff();
  // (A direction without a moment has a zero moment block.)
  PMCAL_THROW_UNLESS(C.allFinite() && (C.diagonal().head<3>().array() > 0).all() &&
                         (C.diagonal().array() >= 0).all() &&
                         eig.eigenvalues().minCoeff() >= -1e-9 * top,
                     InputError,
                     "{}: the covariance (columns cov_*) is not symmetric positive semi-definite "
                     "with a positive diagonal (smallest eigenvalue {:.3g})",
                     t.where(row), eig.eigenvalues().minCoeff());
  return C;
}

/// Appends the 21 upper-triangle cells of `C`, or 21 empty cells.
void append_covariance(std::vector<std::string>& row, const std::optional<Matrix6d>& C) {
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) row.push_back(C ? format_double((*C)(i, j)) : "");
}

/// A standard deviation: the column's value if present and non-empty, else `fallback`.
double sigma(const CsvTable& t, std::size_t row, std::optional<std::size_t> c, double fallback) {
  if (!c) return fallback;
  const double v = t.optional_number(row, *c).value_or(fallback);
  PMCAL_THROW_UNLESS(v > 0, InputError, "{}: column '{}' must be positive, got {}", t.where(row),
                     t.header()[*c], v);
  return v;
}

void read_board_poses(const fs::path& file, Dataset& data,
                      const std::unordered_map<std::string, std::size_t>& by_image) {
  const CsvTable t = CsvTable::read(file);
  const std::size_t c_image = t.column("image");
  const auto c_r = t.columns({"rx", "ry", "rz"}), c_t = t.columns({"tx", "ty", "tz"});
  std::array<std::optional<std::size_t>, 6> c_sd;
  for (int k = 0; k < 6; ++k) c_sd[k] = t.find_column(kBoardSigmaColumns[k]);
  const auto c_cov = find_covariance(t, kBoardAxes);
  for (std::size_t row = 0; row < t.rows(); ++row) {
    Sample& s = sample_of(t, row, c_image, data, by_image);
    PMCAL_THROW_UNLESS(!s.board, InputError, "{}: a second board pose for image '{}'",
                       t.where(row), s.image);
    const Eigen::Vector3d w_CT = t.numbers(row, c_r);  // rotation vector of R_CT
    Eigen::Matrix3d R_CT;
    ceres::AngleAxisToRotationMatrix(w_CT.data(), R_CT.data());  // column-major, as Eigen
    BoardObservation board;
    board.X_CT.linear() = R_CT;
    board.X_CT.translation() = t.numbers(row, c_t);
    if (c_cov) board.covariance = covariance(t, row, *c_cov);
    if (board.covariance) {
      board.sigma = board.covariance->diagonal().cwiseSqrt();  // the sd columns are then ignored
    } else {
      for (int k = 0; k < 6; ++k) board.sigma[k] = sigma(t, row, c_sd[k], board.sigma[k]);
    }
    s.board = board;
  }
}

void read_leg_lines(const fs::path& file, Dataset& data,
                    const std::unordered_map<std::string, std::size_t>& by_image) {
  const CsvTable t = CsvTable::read(file);
  const std::size_t c_image = t.column("image"), c_rod = t.column("rod");
  const auto c_u = t.columns({"ux", "uy", "uz"});
  const std::array<std::optional<std::size_t>, 3> c_m = {t.find_column("mx"), t.find_column("my"),
                                                         t.find_column("mz")};
  const bool has_m = c_m[0] || c_m[1] || c_m[2];
  if (has_m) t.columns({"mx", "my", "mz"});  // all three or none: names the missing one
  const auto c_su = t.find_column("sd_u"), c_sm = t.find_column("sd_m");
  const auto c_cov = find_covariance(t, kRodAxes);
  std::set<std::pair<std::string, int>> seen;  // (image, rod)
  for (std::size_t row = 0; row < t.rows(); ++row) {
    Sample& s = sample_of(t, row, c_image, data, by_image);
    const double rod = t.number(row, c_rod);
    PMCAL_THROW_UNLESS(rod >= 0 && rod <= std::numeric_limits<int>::max() && rod == std::floor(rod),
                       InputError, "{}: 'rod' must be a non-negative integer, got '{}'",
                       t.where(row), t.text(row, c_rod));
    RodObservation obs;
    obs.rod = static_cast<int>(rod);
    PMCAL_THROW_UNLESS(seen.emplace(s.image, obs.rod).second, InputError,
                       "{}: a second line for rod {} of image '{}'", t.where(row), obs.rod,
                       s.image);
    data.rod_rows[{s.image, obs.rod}] = t.where(row);
    obs.u_C = t.numbers(row, c_u);
    const double norm = obs.u_C.norm();
    PMCAL_THROW_UNLESS(norm > 0, InputError, "{}: direction (ux, uy, uz) is zero", t.where(row));
    // Normalise, but keep a direction already unit to rounding as written (exact round trip).
    if (std::abs(norm - 1.0) > 4 * std::numeric_limits<double>::epsilon()) obs.u_C /= norm;
    if (has_m) {
      std::array<std::optional<double>, 3> m;
      int present = 0;
      for (int k = 0; k < 3; ++k) present += (m[k] = t.optional_number(row, *c_m[k])).has_value();
      PMCAL_THROW_UNLESS(present == 0 || present == 3, InputError,
                         "{}: the moment (mx, my, mz) must be given in full or left empty",
                         t.where(row));
      if (present == 3) obs.m_C = Eigen::Vector3d(*m[0], *m[1], *m[2]);
    }
    obs.sigma_u = sigma(t, row, c_su, obs.sigma_u);
    obs.sigma_m = sigma(t, row, c_sm, obs.sigma_m);
    if (c_cov) obs.covariance = covariance(t, row, *c_cov);
    s.rods.push_back(obs);
  }
  for (Sample& s : data.samples)
    std::stable_sort(s.rods.begin(), s.rods.end(),
                     [](const RodObservation& a, const RodObservation& b) { return a.rod < b.rod; });
}

/// Image and set names go into CSV cells unquoted: they must read back as written.
void check_name(const std::string& name, const char* what, const std::string& image) {
  const bool ok = !name.empty() && name.find_first_of(",\n\r") == std::string::npos &&
                  name.front() != '#' && name.find_first_of(" \t") != 0 &&
                  name.find_last_of(" \t") != name.size() - 1;
  PMCAL_THROW_UNLESS(ok, InputError,
                     "cannot write {} '{}'{}: a name must be non-empty, without commas, line "
                     "breaks, surrounding blanks or a leading '#'",
                     what, name, name == image ? "" : fmt::format(" of image '{}'", image));
}

/// `first`, then the numbers of `v` with round-trip digits.
std::vector<std::string> cells(std::vector<std::string> out, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(format_double(v[i]));
  return out;
}

}  // namespace

std::string read_dataset_mechanism(const fs::path& dir) { return read_manifest(dir).mechanism; }

Dataset read_dataset(const fs::path& dir, int num_actuators) {
  assert(num_actuators > 0);
  const Manifest m = read_manifest(dir);
  Dataset data;
  data.dir = dir;
  data.mechanism = m.mechanism;
  data.geometry_file = m.geometry;
  data.joints_file = m.joints;
  data.camera_file = m.camera;
  data.image_dir = m.images;
  data.board = m.board;
  std::unordered_map<std::string, std::size_t> by_image;
  read_joints(m.joints, num_actuators, data, by_image);
  if (is_file(m.board_poses)) read_board_poses(m.board_poses, data, by_image);
  if (is_file(m.leg_lines)) read_leg_lines(m.leg_lines, data, by_image);
  return data;
}

std::string joint_row(const Dataset& data, std::size_t k) {
  const std::string line =
      k < data.joint_lines.size() ? fmt::format(" (line {})", data.joint_lines[k]) : "";
  return fmt::format("{}: row {}{}, image '{}'", data.joints_file.string(), k + 1, line,
                     data.samples[k].image);
}

void check_joint_strokes(const Dataset& data, const ParameterSet& geometry,
                         std::string_view geometry_source) {
  const Strokes& strokes = geometry.strokes();
  for (std::size_t k = 0; k < data.samples.size(); ++k) {
    const Sample& s = data.samples[k];
    PMCAL_THROW_UNLESS(s.q.size() == strokes.lower.size(), InputError,
                       "{}: {} joint values, the geometry '{}' has {} strokes", joint_row(data, k),
                       s.q.size(), geometry_source, strokes.lower.size());
    for (Eigen::Index i = 0; i < s.q.size(); ++i)
      PMCAL_THROW_UNLESS(s.q[i] >= strokes.lower[i] && s.q[i] <= strokes.upper[i], InputError,
                         "{}: q{} = {} is outside its stroke [{}, {}] in the geometry '{}'",
                         joint_row(data, k), i + 1, s.q[i], strokes.lower[i], strokes.upper[i],
                         geometry_source);
  }
}

void check_dataset_rows(const Dataset& data, const MechanismModel& model,
                        const ParameterSet& geometry) {
  const Eigen::VectorXd& xi = geometry.values();
  const PoseBox box = model.workspace_box();
  const Eigen::VectorXd periods = model.pose_periods(xi);
  const Eigen::VectorXd extent = box.upper - box.lower;
  for (std::size_t k = 0; k < data.samples.size(); ++k) {
    const Eigen::VectorXd& q = data.samples[k].q;
    Eigen::VectorXd X, q_back;
    std::string why;
    try {
      X = model.dkm(xi, q);
      if (X.allFinite()) q_back = model.ikm(xi, X);
    } catch (const Error& e) {
      why = e.what();
    }
    const double tolerance = 1e-6 * (1.0 + q.cwiseAbs().maxCoeff());
    if (why.empty() && !X.allFinite())
      why = fmt::format("the direct kinematics of ({}) gives a non-finite pose", fmt::join(q, ", "));
    else if (why.empty() &&
             (q_back.size() != q.size() || !((q_back - q).cwiseAbs().maxCoeff() <= tolerance)))
      why = fmt::format("the inverse kinematics of the direct kinematics' pose of ({}) does not "
                        "give them back", fmt::join(q, ", "));
    PMCAL_THROW_UNLESS(why.empty(), InputError,
                       "{}: the joint values do not assemble the mechanism: {}",
                       joint_row(data, k), why);
    for (Eigen::Index j = 0; j < X.size(); ++j) {
      if (j >= periods.size() || periods[j] != 0 || !std::isfinite(extent[j])) continue;
      PMCAL_THROW_UNLESS(X[j] >= box.lower[j] - extent[j] && X[j] <= box.upper[j] + extent[j],
                         InputError,
                         "{}: the joint values ({}) put {} = {} far outside the workspace "
                         "[{}, {}] (a corrupt encoder value?)",
                         joint_row(data, k), fmt::join(q, ", "), model.pose_names()[j], X[j],
                         box.lower[j], box.upper[j]);
    }
    const std::size_t rods = model.legs(xi, X).size();
    for (const RodObservation& r : data.samples[k].rods) {
      if (static_cast<std::size_t>(r.rod) < rods) continue;
      const auto where = data.rod_rows.find({data.samples[k].image, r.rod});
      throw InputError(fmt::format("{}: rod {} of image '{}' does not exist (mechanism '{}' has "
                                   "{} rods)",
                                   where == data.rod_rows.end() ? "leg lines" : where->second,
                                   r.rod, data.samples[k].image, model.name(), rods));
    }
  }
}

std::vector<std::pair<std::string, std::string>> dataset_files(const Dataset& data,
                                                               const fs::path& dir,
                                                               const ParameterSet& nominal) {
  PMCAL_THROW_UNLESS(nominal.mechanism() == data.mechanism, InputError,
                     "cannot write dataset '{}': its mechanism is '{}' but the geometry is for '{}'",
                     dir.string(), data.mechanism, nominal.mechanism());
  PMCAL_THROW_UNLESS(!data.samples.empty(), InputError, "cannot write dataset '{}': no samples",
                     dir.string());
  const Eigen::Index n = data.samples.front().q.size();
  std::vector<std::string> header = {"image", "set"};
  for (Eigen::Index i = 1; i <= n; ++i) header.push_back(fmt::format("q{}", i));
  std::string joints = csv_line(header);
  // The covariance columns are written when some observation has a covariance.
  bool board_cov = false, rod_cov = false;
  for (const Sample& s : data.samples) {
    board_cov = board_cov || (s.board && s.board->covariance);
    for (const RodObservation& r : s.rods) rod_cov = rod_cov || r.covariance.has_value();
  }
  std::vector<std::string> board_header = {"image", "rx", "ry", "rz", "tx", "ty", "tz"};
  board_header.insert(board_header.end(), kBoardSigmaColumns.begin(), kBoardSigmaColumns.end());
  std::vector<std::string> rod_header = {"image", "rod", "ux", "uy", "uz",
                                         "mx",    "my",  "mz", "sd_u", "sd_m"};
  if (board_cov)
    for (const std::string& c : covariance_columns(kBoardAxes)) board_header.push_back(c);
  if (rod_cov)
    for (const std::string& c : covariance_columns(kRodAxes)) rod_header.push_back(c);
  std::string boards = csv_line(board_header);
  std::string legs = csv_line(rod_header);
  std::set<std::string> images;
  for (const Sample& s : data.samples) {
    check_name(s.image, "image", s.image);
    check_name(s.set, "set", s.image);
    PMCAL_THROW_UNLESS(images.insert(s.image).second, InputError,
                       "cannot write dataset '{}': duplicate image '{}'", dir.string(), s.image);
    PMCAL_THROW_UNLESS(s.q.size() == n && s.q.allFinite(), InputError,
                       "cannot write image '{}': q must hold {} finite values", s.image, n);
    joints += csv_line(cells({s.image, s.set}, s.q));
    if (s.board) {
      Eigen::Vector3d w_CT;
      const Eigen::Matrix3d R_CT = s.board->X_CT.linear();
      ceres::RotationMatrixToAngleAxis(R_CT.data(), w_CT.data());
      Eigen::VectorXd v(12);
      v << w_CT, s.board->X_CT.translation(), s.board->sigma;
      PMCAL_THROW_UNLESS(v.allFinite() && (s.board->sigma.array() > 0).all(), InputError,
                         "cannot write the board pose of image '{}': non-finite value or "
                         "non-positive standard deviation", s.image);
      PMCAL_THROW_UNLESS(!s.board->covariance || s.board->covariance->allFinite(), InputError,
                         "cannot write the board pose of image '{}': non-finite covariance",
                         s.image);
      std::vector<std::string> row = cells({s.image}, v);
      if (board_cov) append_covariance(row, s.board->covariance);
      boards += csv_line(row);
    }
    for (const RodObservation& r : s.rods) {
      PMCAL_THROW_UNLESS(r.rod >= 0 && r.u_C.allFinite() && r.u_C.norm() > 0 &&
                             (!r.m_C || r.m_C->allFinite()) && r.sigma_u > 0 && r.sigma_m > 0,
                         InputError,
                         "cannot write rod {} of image '{}': negative rod, zero or non-finite "
                         "line, or non-positive standard deviation", r.rod, s.image);
      std::vector<std::string> row = cells({s.image, std::to_string(r.rod)}, r.u_C);
      for (int k = 0; k < 3; ++k) row.push_back(r.m_C ? format_double((*r.m_C)[k]) : "");
      row.push_back(format_double(r.sigma_u));
      row.push_back(format_double(r.sigma_m));
      PMCAL_THROW_UNLESS(!r.covariance || r.covariance->allFinite(), InputError,
                         "cannot write rod {} of image '{}': non-finite covariance", r.rod,
                         s.image);
      if (rod_cov) append_covariance(row, r.covariance);
      legs += csv_line(row);
    }
  }
  std::vector<std::pair<std::string, std::string>> files;
  std::string manifest =
      fmt::format("# pmcal dataset (docs/dataset.md)\nmechanism: {}\ngeometry: geometry.yaml\n",
                  data.mechanism);
  if (data.camera_file) {
    const fs::path target = dir / "camera.yaml";
    if (!fs::exists(target) || !fs::equivalent(*data.camera_file, target))
      files.emplace_back("camera.yaml", read_text_file(*data.camera_file));
    manifest += "camera: camera.yaml\n";
  }
  if (data.image_dir) {
    const fs::path relative = data.image_dir->lexically_relative(dir);
    manifest += fmt::format("images: {}\n", relative.empty() ? data.image_dir->string() : relative.string());
  }
  if (data.board) manifest += fmt::format("board: {}\n", *data.board);
  files.emplace_back("geometry.yaml", nominal.to_yaml());
  files.emplace_back("joints.csv", std::move(joints));
  files.emplace_back("board_poses.csv", std::move(boards));
  files.emplace_back("leg_lines.csv", std::move(legs));
  files.emplace_back(kManifest, std::move(manifest));
  return files;
}

void write_dataset(const Dataset& data, const fs::path& dir, const ParameterSet& nominal) {
  const auto files = dataset_files(data, dir, nominal);  // checked before anything is written
  std::error_code ec;
  fs::create_directories(dir, ec);
  PMCAL_THROW_UNLESS(!ec, InputError, "cannot create dataset directory '{}': {}", dir.string(),
                     ec.message());
  for (const auto& [name, content] : files) write_file_atomically(dir / name, content);
}

}  // namespace pmcal
