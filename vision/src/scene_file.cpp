// Scene files (scene_file.hpp, docs/rendering.md).
#include "pmcal/vision/scene_file.hpp"

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <limits>
#include <map>

#include "pmcal/core/csv.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/core/yaml.hpp"

namespace pmcal {

namespace fs = std::filesystem;

/// A mechanism's built-in scene, in its package folder (loader.hpp).
constexpr const char* kSceneFile = "scene.yaml";
constexpr const char* kBodiesFile = "bodies.yaml";  // drawn by the realism presets

namespace {

/// fs::is_regular_file without its exception: a name the system refuses to look up (a
/// component over 255 bytes, a symlink loop) names no file, which the caller reports.
bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string where(const fs::path& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line < 0 ? file.string() : fmt::format("{}:{}", file.string(), mark.line + 1);
}

std::string join(const std::set<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void check_map(const YAML::Node& node, const fs::path& file, const std::string& field,
               const std::set<std::string>& known) {
  PMCAL_THROW_UNLESS(node.IsMap(), InputError, "{}: field '{}' must be a map", where(file, node),
                     field);
  for (const auto& kv : node) {
    PMCAL_THROW_UNLESS(kv.first.IsScalar(), InputError, "{}: a field name in '{}' must be text",
                       where(file, kv.first), field);
    PMCAL_THROW_UNLESS(known.count(kv.first.Scalar()), InputError,
                       "{}: unknown field '{}.{}' (expected one of: {})", where(file, kv.first),
                       field, kv.first.Scalar(), join(known));
  }
}

double number(const YAML::Node& node, const fs::path& file, const std::string& field) {
  double v = 0.0;
  bool ok = node.IsScalar();
  if (ok) {
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  PMCAL_THROW_UNLESS(ok && std::isfinite(v), InputError,
                     "{}: field '{}' must be a finite number, got '{}'", where(file, node), field,
                     node.IsScalar() ? node.Scalar() : std::string("(not a number)"));
  return v;
}

long long integer(const YAML::Node& node, const fs::path& file, const std::string& field,
                  long long lower, long long upper) {
  long long v = 0;
  bool ok = node.IsScalar();
  if (ok) {
    try {
      v = node.as<long long>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  PMCAL_THROW_UNLESS(ok, InputError, "{}: field '{}' must be an integer, got '{}'",
                     where(file, node), field,
                     node.IsScalar() ? node.Scalar() : std::string("(not an integer)"));
  PMCAL_THROW_UNLESS(v >= lower && v <= upper, InputError,
                     "{}: field '{}' must be in [{}, {}], got {}", where(file, node), field, lower,
                     upper, v);
  return v;
}

std::string text(const YAML::Node& node, const fs::path& file, const std::string& field) {
  PMCAL_THROW_UNLESS(node.IsScalar() && !node.Scalar().empty(), InputError,
                     "{}: field '{}' must be text", where(file, node), field);
  return node.Scalar();
}

Eigen::VectorXd numbers(const YAML::Node& node, const fs::path& file, const std::string& field) {
  PMCAL_THROW_UNLESS(node.IsSequence(), InputError, "{}: field '{}' must be a list of numbers",
                     where(file, node), field);
  Eigen::VectorXd v(static_cast<Eigen::Index>(node.size()));
  for (std::size_t k = 0; k < node.size(); ++k)
    v[static_cast<Eigen::Index>(k)] = number(node[k], file, fmt::format("{}[{}]", field, k));
  return v;
}

Eigen::Vector3d vector3(const YAML::Node& node, const fs::path& file, const std::string& field) {
  const Eigen::VectorXd v = numbers(node, file, field);
  PMCAL_THROW_UNLESS(v.size() == 3, InputError, "{}: field '{}' must have 3 numbers, got {}",
                     where(file, node), field, v.size());
  return v;
}

fs::path relative_to(const fs::path& file, const std::string& name) {
  const fs::path p(name);
  return p.is_absolute() || file.empty() ? p : file.parent_path() / p;
}

Eigen::Matrix3d rotation(const Eigen::Vector3d& rv) {
  const double angle = rv.norm();
  return angle < 1e-300 ? Eigen::Matrix3d::Identity()
                        : Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix();
}

/// {position, rotation_vector}: a pose.
Eigen::Isometry3d pose(const YAML::Node& node, const fs::path& file, const std::string& field) {
  check_map(node, file, field, {"position", "rotation_vector"});
  for (const char* key : {"position", "rotation_vector"})
    PMCAL_THROW_UNLESS(node[key], InputError, "{}: field '{}' needs '{}'", where(file, node), field,
                       key);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = vector3(node["position"], file, field + ".position");
  X.linear() = rotation(vector3(node["rotation_vector"], file, field + ".rotation_vector"));
  return X;
}

/// One entry of a bodies file (docs/rendering.md).
Body body(const YAML::Node& node, const fs::path& file, const std::string& field) {
  check_map(node, file, field,
            {"name", "frame", "rod", "shape", "size", "diameter", "length", "position",
             "rotation_vector", "albedo"});
  Body b;
  b.name = node["name"] ? text(node["name"], file, field + ".name") : field;
  const std::string frame = node["frame"] ? text(node["frame"], file, field + ".frame") : "base";
  static const std::map<std::string, Body::Frame> frames = {{"base", Body::Frame::kBase},
                                                            {"end_effector", Body::Frame::kEndEffector},
                                                            {"rod_a", Body::Frame::kRodA},
                                                            {"rod_b", Body::Frame::kRodB}};
  PMCAL_THROW_UNLESS(frames.count(frame), InputError,
                     "{}: field '{}.frame' must be base, end_effector, rod_a or rod_b, got '{}'",
                     where(file, node), field, frame);
  b.frame = frames.at(frame);
  if (b.frame == Body::Frame::kRodA || b.frame == Body::Frame::kRodB) {
    PMCAL_THROW_UNLESS(node["rod"], InputError, "{}: field '{}' is attached to a rod end: it needs 'rod'",
                       where(file, node), field);
    b.rod = static_cast<int>(integer(node["rod"], file, field + ".rod", 0, 1000));
  }
  const std::string shape = node["shape"] ? text(node["shape"], file, field + ".shape") : "box";
  PMCAL_THROW_UNLESS(shape == "box" || shape == "cylinder", InputError,
                     "{}: field '{}.shape' must be box or cylinder, got '{}'", where(file, node),
                     field, shape);
  const auto positive = [&](const char* key) {
    PMCAL_THROW_UNLESS(node[key], InputError, "{}: field '{}' ({}) needs '{}'", where(file, node),
                       field, shape, key);
    const double v = number(node[key], file, field + "." + key);
    PMCAL_THROW_UNLESS(v > 0.0, InputError, "{}: field '{}.{}' must be positive, got {}",
                       where(file, node[key]), field, key, v);
    return v;
  };
  if (shape == "box") {
    b.shape = Body::Shape::kBox;
    PMCAL_THROW_UNLESS(node["size"], InputError, "{}: field '{}' (box) needs 'size'",
                       where(file, node), field);
    b.size = vector3(node["size"], file, field + ".size");
    PMCAL_THROW_UNLESS(b.size.minCoeff() > 0.0, InputError,
                       "{}: field '{}.size' must be positive, got [{}, {}, {}]",
                       where(file, node["size"]), field, b.size.x(), b.size.y(), b.size.z());
  } else {
    b.shape = Body::Shape::kCylinder;
    const double d = positive("diameter");
    b.size = Eigen::Vector3d(d, d, positive("length"));
  }
  if (node["position"]) b.X_FS.translation() = vector3(node["position"], file, field + ".position");
  if (node["rotation_vector"])
    b.X_FS.linear() = rotation(vector3(node["rotation_vector"], file, field + ".rotation_vector"));
  if (node["albedo"]) {
    b.albedo = number(node["albedo"], file, field + ".albedo");
    PMCAL_THROW_UNLESS(b.albedo >= 0.0 && b.albedo <= 255.0, InputError,
                       "{}: field '{}.albedo' must be in [0, 255], got {}",
                       where(file, node["albedo"]), field, b.albedo);
  }
  return b;
}

/// The camera pose X_BC: {position, rotation_vector} or {position, look_at, up}.
Eigen::Isometry3d camera_pose(const YAML::Node& node, const fs::path& file) {
  const std::string field = "camera_pose";
  PMCAL_THROW_UNLESS(node.IsMap(), InputError, "{}: field '{}' must be a map", where(file, node),
                     field);
  if (!node["look_at"] && !node["up"]) return pose(node, file, field);
  check_map(node, file, field, {"position", "look_at", "up"});
  for (const char* key : {"position", "look_at", "up"})
    PMCAL_THROW_UNLESS(node[key], InputError, "{}: field '{}' needs '{}'", where(file, node), field,
                       key);
  const Eigen::Vector3d p = vector3(node["position"], file, field + ".position");
  const Eigen::Vector3d target = vector3(node["look_at"], file, field + ".look_at");
  const Eigen::Vector3d up = vector3(node["up"], file, field + ".up");
  return look_at_pose(p, target, up, where(file, node));
}

std::vector<Eigen::VectorXd> joints_csv(const fs::path& csv, const std::string& at) {
  if (!is_file(csv))
    throw InputError(fmt::format("{}: field 'joints': no file '{}'", at, csv.string()));
  const CsvTable table = CsvTable::read(csv);
  std::vector<std::string> names;
  while (table.find_column(fmt::format("q{}", names.size() + 1)))
    names.push_back(fmt::format("q{}", names.size() + 1));
  PMCAL_THROW_UNLESS(!names.empty(), InputError, "{}: no column q1 (expected q1..qn)",
                     csv.string());
  PMCAL_THROW_UNLESS(table.rows() > 0, InputError, "{}: no rows", csv.string());
  const std::vector<std::size_t> columns = table.columns(names);
  std::vector<Eigen::VectorXd> out;
  for (std::size_t r = 0; r < table.rows(); ++r) out.push_back(table.numbers(r, columns));
  return out;
}

}  // namespace

Eigen::Isometry3d look_at_pose(const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                               const Eigen::Vector3d& up, const std::string& where) {
  const Eigen::Vector3d view = target - position;
  PMCAL_THROW_UNLESS(view.norm() > 1e-9, InputError, "{}: camera_pose: look_at equals position",
                     where);
  const Eigen::Vector3d z = view.normalized();
  const Eigen::Vector3d up_in_image = up - up.dot(z) * z;
  PMCAL_THROW_UNLESS(up.norm() > 1e-9 && up_in_image.norm() > 1e-6 * up.norm(), InputError,
                     "{}: camera_pose: 'up' is zero or along the viewing direction", where);
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d y = -up_in_image.normalized();  // image rows go down
  X_BC.linear().col(0) = y.cross(z);
  X_BC.linear().col(1) = y;
  X_BC.linear().col(2) = z;
  X_BC.translation() = position;
  return X_BC;
}

Eigen::Isometry3d centred_board_pose(const BoardSpec& board, const Eigen::Isometry3d& X_BC) {
  // Board axes along the camera's at the reference pose (R_BE = I there), so that
  // z_T points away from the camera and the printed face (toward -z_T) faces it.
  Eigen::Isometry3d X_ET = Eigen::Isometry3d::Identity();
  X_ET.linear() = X_BC.linear();
  const Eigen::Vector2d c = board.top_left_T() + board.size() / 2;
  X_ET.translation() = -(X_ET.linear() * Eigen::Vector3d(c.x(), c.y(), 0.0));
  return X_ET;
}

namespace {

/// The built-in scene of a mechanism, or nothing and why.
using BaseScene = std::function<std::optional<SceneFile>(const std::string&, std::string* why)>;

/// The scene of `doc` over `base` (the mechanism's built-in scene) when there is one;
/// without, camera_pose and board are required.
SceneFile parse_over(const YAML::Node& doc, const fs::path& file,
                     const std::set<std::string>& extra_fields, const BaseScene& base) {
  PMCAL_THROW_UNLESS(doc.IsMap(), InputError, "{}: a scene must be a map with a 'mechanism'",
                     where(file, doc));
  std::set<std::string> known = {"mechanism", "geometry",   "parameters", "camera", "camera_pose",
                                 "board",     "board_pose", "render",     "joints"};
  for (const auto& kv : doc) {
    PMCAL_THROW_UNLESS(kv.first.IsScalar(), InputError, "{}: a field name must be text",
                       where(file, kv.first));
    const std::string& key = kv.first.Scalar();
    if (known.count(key) || extra_fields.count(key)) continue;
    std::set<std::string> all = known;
    all.insert(extra_fields.begin(), extra_fields.end());
    throw InputError(fmt::format("{}: unknown field '{}' (expected one of: {})",
                                 where(file, kv.first), key, join(all)));
  }
  PMCAL_THROW_UNLESS(doc["mechanism"], InputError, "{}: missing field 'mechanism'", file.string());
  const std::string mechanism = text(doc["mechanism"], file, "mechanism");

  // Fields not given keep the mechanism's built-in scene, if it has one.
  std::string no_base;
  std::optional<SceneFile> built_in = base(mechanism, &no_base);
  const bool has_default = built_in.has_value();
  SceneFile s;
  if (built_in) {
    s = std::move(*built_in);
  } else {
    s.mechanism = mechanism;
    s.camera = paper_camera();
  }
  for (const char* required : {"camera_pose", "board"})
    PMCAL_THROW_UNLESS(has_default || doc[required], InputError,
                       "{}: missing field '{}' (mechanism '{}' has no built-in scene: {})",
                       file.string(), required, mechanism, no_base);

  if (const YAML::Node g = doc["geometry"]) {
    const fs::path p = relative_to(file, text(g, file, "geometry"));
    PMCAL_THROW_UNLESS(is_file(p), InputError, "{}: field 'geometry': no file '{}'",
                       where(file, g), p.string());
    s.geometry_file = p;
  }
  if (const YAML::Node p = doc["parameters"]) {
    PMCAL_THROW_UNLESS(p.IsMap(), InputError, "{}: field 'parameters' must be a map of numbers",
                       where(file, p));
    for (const auto& kv : p) {
      const std::string name = text(kv.first, file, "parameters");
      s.parameters.emplace_back(name, number(kv.second, file, "parameters." + name));
    }
  }
  if (const YAML::Node c = doc["camera"]) {
    const std::string name = text(c, file, "camera");
    if (name == "paper") {
      s.camera = paper_camera();
      s.camera_file.reset();
    } else {
      const fs::path p = relative_to(file, name);
      PMCAL_THROW_UNLESS(is_file(p), InputError,
                         "{}: field 'camera': no intrinsics file '{}' (or 'paper')", where(file, c),
                         p.string());
      s.camera = read_camera(p);
      s.camera_file = p;
    }
  }
  if (const YAML::Node c = doc["camera_pose"]) s.X_BC = camera_pose(c, file);
  if (const YAML::Node b = doc["board"]) {
    const std::string spec = text(b, file, "board");
    try {
      s.board = parse_board_spec(spec);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: field 'board': {}", where(file, b), e.what()));
    }
  }
  if (const YAML::Node b = doc["board_pose"]) {
    if (b.IsScalar()) {
      PMCAL_THROW_UNLESS(b.Scalar() == "centred" || b.Scalar() == "centered", InputError,
                         "{}: field 'board_pose' must be 'centred' or a map with position and "
                         "rotation_vector, got '{}'",
                         where(file, b), b.Scalar());
      s.X_ET = centred_board_pose(s.board, s.X_BC);
    } else {
      s.X_ET = pose(b, file, "board_pose");
    }
  } else if (!has_default) {
    s.X_ET = centred_board_pose(s.board, s.X_BC);
  }
  if (const YAML::Node r = doc["render"]) {
    check_map(r, file, "render",
              {"supersampling", "blur_sigma_px", "noise_sd", "seed", "background", "draw_board",
               "realism", "bodies"});
    if (const YAML::Node b = r["bodies"]) {
      const std::string name = text(b, file, "render.bodies");
      s.render.bodies.clear();
      if (name != "none") {
        const fs::path p = relative_to(file, name);
        PMCAL_THROW_UNLESS(is_file(p), InputError,
                           "{}: field 'render.bodies': no file '{}' (or 'none')", where(file, b),
                           p.string());
        s.render.bodies = read_bodies(p);
      }
    }
    if (const YAML::Node m = r["realism"]) {
      try {
        s.render.realism = parse_realism(text(m, file, "render.realism"));
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: field 'render.realism': {}", where(file, m), e.what()));
      }
    }
    if (r["supersampling"])
      s.render.supersampling =
          static_cast<int>(integer(r["supersampling"], file, "render.supersampling", 1, 16));
    const auto non_negative = [&](const char* key, double& v) {
      if (!r[key]) return;
      v = number(r[key], file, fmt::format("render.{}", key));
      PMCAL_THROW_UNLESS(v >= 0.0, InputError, "{}: field 'render.{}' must not be negative, got {}",
                         where(file, r[key]), key, v);
    };
    non_negative("blur_sigma_px", s.render.blur_sigma_px);
    non_negative("noise_sd", s.render.noise_sd);
    if (r["seed"])
      s.render.seed = static_cast<std::uint64_t>(
          integer(r["seed"], file, "render.seed", 0, std::numeric_limits<long long>::max()));
    if (r["background"])
      s.render.background =
          static_cast<int>(integer(r["background"], file, "render.background", 0, 255));
    if (const YAML::Node d = r["draw_board"]) {
      bool ok = d.IsScalar();
      try {
        if (ok) s.render.draw_board = d.as<bool>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
      PMCAL_THROW_UNLESS(ok, InputError, "{}: field 'render.draw_board' must be true or false",
                         where(file, d));
    }
  }
  if (const YAML::Node j = doc["joints"]) {
    s.joints.clear();
    if (j.IsScalar()) {
      s.joints = joints_csv(relative_to(file, j.Scalar()), where(file, j));
    } else {
      PMCAL_THROW_UNLESS(j.IsSequence(), InputError,
                         "{}: field 'joints' must be a list of encoder-value lists or a CSV file",
                         where(file, j));
      for (std::size_t k = 0; k < j.size(); ++k) {
        const std::string field = fmt::format("joints[{}]", k);
        s.joints.push_back(numbers(j[k], file, field));
        PMCAL_THROW_UNLESS(
            s.joints.back().size() > 0 && s.joints.back().size() == s.joints.front().size(),
            InputError, "{}: field '{}' has {} values, expected {}", where(file, j[k]), field,
            s.joints.back().size(), s.joints.front().size());
      }
    }
  }
  return s;
}

YAML::Node load_yaml(const fs::path& file) {
  return load_yaml_file(file, "scene file");
}

}  // namespace

SceneFile parse_scene(const YAML::Node& doc, const fs::path& file,
                      const std::set<std::string>& extra_fields, const PluginLoader& loader) {
  return parse_over(doc, file, extra_fields, [&](const std::string& mechanism, std::string* why) {
    // A package's scene.yaml that fails to parse is an error, not "no built-in scene".
    if (mechanism_data_file(loader, mechanism, kSceneFile))
      return std::optional<SceneFile>(default_scene(mechanism, loader));
    *why = missing_mechanism_file(loader, mechanism, kSceneFile);
    return std::optional<SceneFile>();
  });
}

std::vector<Body> read_bodies(const fs::path& file) {
  const YAML::Node doc = load_yaml(file);
  PMCAL_THROW_UNLESS(doc.IsMap() && doc["bodies"] && doc["bodies"].IsSequence(), InputError,
                     "{}: a bodies file must be a map with a list 'bodies'", file.string());
  check_map(doc, file, "", {"bodies"});
  std::vector<Body> bodies;
  for (std::size_t k = 0; k < doc["bodies"].size(); ++k)
    bodies.push_back(body(doc["bodies"][k], file, fmt::format("bodies[{}]", k)));
  return bodies;
}

SceneFile read_scene(const fs::path& file, const PluginLoader& loader) {
  return parse_scene(load_yaml(file), file, {}, loader);
}

SceneFile default_scene(const std::string& mechanism, const PluginLoader& loader) {
  const std::optional<fs::path> file = mechanism_data_file(loader, mechanism, kSceneFile);
  PMCAL_THROW_UNLESS(file.has_value(), InputError,
                     "no built-in scene: {}; write a scene file with camera_pose and board "
                     "(docs/rendering.md)",
                     missing_mechanism_file(loader, mechanism, kSceneFile));
  // The package's scene is complete: it is parsed over no other.
  SceneFile s = parse_over(load_yaml(*file), *file, {},
                           [](const std::string&, std::string* why) {
                             *why = "a built-in scene is parsed over none";
                             return std::optional<SceneFile>();
                           });
  PMCAL_THROW_UNLESS(s.mechanism == mechanism, InputError,
                     "{}: the built-in scene of mechanism '{}' names mechanism '{}'",
                     file->string(), mechanism, s.mechanism);
  if (const auto bodies = mechanism_data_file(loader, mechanism, kBodiesFile))
    if (s.render.bodies.empty()) s.render.bodies = read_bodies(*bodies);
  return s;
}

}  // namespace pmcal
