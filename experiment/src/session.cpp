#include "pmcal/experiment/session.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <thread>

#include "pmcal/identification/dataset.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/observers/legs/edge_search.hpp"
#include "pmcal/observers/legs/legs_observer.hpp"
#include "pmcal/observers/legs/limbs.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "yaml_fields.hpp"

namespace pmcal {

namespace fs = std::filesystem;
using internal::as_double;
using internal::as_int;
using internal::as_string;
using internal::check_map;
using internal::where;

const std::set<std::string>& session_fields() {
  static const std::set<std::string> fields = {"truth", "pose_sets", "measurement", "noise",
                                               "seed"};
  return fields;
}

namespace {

fs::path relative_to(const fs::path& file, const std::string& name) {
  const fs::path p(name);
  return p.is_absolute() || file.empty() ? p : file.parent_path() / p;
}

/// Sets geometry parameters from a map {name: value}, naming unknown ones.
constexpr int kMaxPoses = 100'000;  // per pose set; docs/formats.md, "Limits and refusals"

void set_parameters(ParameterSet& g, const YAML::Node& map, const fs::path& file,
                    const std::string& field, bool within_bounds) {
  PMCAL_THROW_UNLESS(map.IsMap(), InputError, "{}: field '{}' must be a map of parameter values",
                     where(file, map), field);
  for (const auto& kv : map) {
    const std::string name = kv.first.as<std::string>();
    PMCAL_THROW_UNLESS(g.find(name).has_value(), InputError,
                       "{}: field '{}': mechanism '{}' has no parameter '{}'",
                       where(file, kv.first), field, g.mechanism(), name);
    const double v = as_double(kv.second, file, field + "." + name);
    if (within_bounds)
      g.set_checked(name, v, fmt::format("{}: field '{}.{}'", where(file, kv.second), field, name));
    else
      g.set(name, v);
  }
}

}  // namespace

NoiseLevels parse_noise(const YAML::Node& node, const fs::path& file, const std::string& field) {
  check_map(node, file, field, {"board_position", "board_angle", "leg_direction", "leg_moment"});
  NoiseLevels n;
  const auto get = [&](const char* key, double& v) {
    if (!node[key]) return;
    v = as_double(node[key], file, field + "." + key);
    PMCAL_THROW_UNLESS(v >= 0, InputError, "{}: field '{}.{}' must not be negative, got {}",
                       where(file, node[key]), field, key, v);
  };
  get("board_position", n.board_position);
  get("board_angle", n.board_angle);
  get("leg_direction", n.leg_direction);
  get("leg_moment", n.leg_moment);
  return n;
}

SessionSpec parse_session(const PluginLoader& loader, const YAML::Node& doc, const fs::path& file,
                          const std::set<std::string>& extra) {
  // The mechanism first, so that a misspelt one is named as such.
  PMCAL_THROW_UNLESS(doc.IsMap() && doc["mechanism"], InputError, "{}: missing field 'mechanism'",
                     file.string());
  const std::string mechanism = as_string(doc["mechanism"], file, "mechanism");
  try {
    (void)loader.load_mechanism(mechanism);
  } catch (const Error& e) {
    throw InputError(fmt::format("{}: unknown mechanism '{}': {}", where(file, doc["mechanism"]),
                                 mechanism, e.what()));
  }
  std::set<std::string> fields = session_fields();
  fields.insert(extra.begin(), extra.end());
  return session_from_scene(loader, parse_scene(doc, file, fields, loader), doc, file);
}

SessionSpec session_from_scene(const PluginLoader& loader, const SceneFile& scene,
                               const YAML::Node& doc, const fs::path& file) {
  SessionSpec spec;
  spec.model = loader.load_mechanism(scene.mechanism);
  spec.nominal = spec.model->nominal();
  if (scene.geometry_file) spec.nominal.load_yaml(*scene.geometry_file);
  for (const auto& [name, value] : scene.parameters) {
    PMCAL_THROW_UNLESS(spec.nominal.find(name).has_value(), InputError,
                       "{}: mechanism '{}' has no parameter '{}'", file.string(), scene.mechanism,
                       name);
    spec.nominal.set_checked(name, value, fmt::format("{}: field 'parameters'", file.string()));
  }
  spec.camera = scene.camera;
  spec.board = scene.board;
  spec.render = scene.render;
  spec.setup.X_CB = scene.X_BC.inverse();
  spec.setup.X_ET = scene.X_ET;

  if (doc["seed"]) spec.seed = static_cast<std::uint64_t>(as_int(doc["seed"], file, "seed"));

  spec.truth = spec.nominal;
  if (const YAML::Node t = doc["truth"]) {
    check_map(t, file, "truth", {"geometry", "parameters", "tolerances", "seed"});
    if (t["geometry"]) {
      const fs::path g = relative_to(file, as_string(t["geometry"], file, "truth.geometry"));
      std::error_code ec;  // a name too long to look up is no file either
      PMCAL_THROW_UNLESS(fs::is_regular_file(g, ec), InputError,
                         "{}: field 'truth.geometry': no file '{}'", where(file, t["geometry"]),
                         g.string());
      spec.truth.load_yaml(g);
    }
    if (t["parameters"])
      set_parameters(spec.truth, t["parameters"], file, "truth.parameters", true);
    if (t["tolerances"]) {
      ParameterSet sd = spec.truth;
      sd.values().setZero();
      // `free: SD` is the tolerance of every free parameter the map does not name.
      YAML::Node named(YAML::NodeType::Map);
      if (t["tolerances"].IsMap())
        for (const auto& kv : t["tolerances"])
          if (kv.first.as<std::string>() != "free") named[kv.first] = kv.second;
      if (t["tolerances"].IsMap() && t["tolerances"]["free"]) {
        const double all = as_double(t["tolerances"]["free"], file, "truth.tolerances.free");
        for (Eigen::Index i = 0; i < sd.values().size(); ++i)
          if (!sd.fixed(static_cast<std::size_t>(i))) sd.values()[i] = all;
      }
      set_parameters(sd, t["tolerances"].IsMap() ? named : t["tolerances"], file,
                     "truth.tolerances", false);
      std::uint64_t seed = spec.seed;
      if (t["seed"]) seed = static_cast<std::uint64_t>(as_int(t["seed"], file, "truth.seed"));
      std::mt19937_64 rng(seed ^ 0x7275746800000000ull);
      std::normal_distribution<double> gauss(0.0, 1.0);
      for (Eigen::Index i = 0; i < sd.values().size(); ++i) {
        PMCAL_THROW_UNLESS(
            sd.values()[i] >= 0, InputError, "{}: tolerance of '{}' must not be negative",
            where(file, t["tolerances"]), sd.info()[static_cast<std::size_t>(i)].name);
        if (sd.values()[i] > 0) spec.truth.values()[i] += sd.values()[i] * gauss(rng);
      }
    }
  }

  if (const YAML::Node p = doc["pose_sets"]) {
    check_map(p, file, "pose_sets",
              {"base_rotation", "base_translation", "identification", "validation", "line",
               "locked", "line_length", "line_axis"});
    const auto count = [&](const char* key, int& v, int lower) {
      if (p[key]) v = as_int(p[key], file, fmt::format("pose_sets.{}", key), lower, kMaxPoses);
    };
    count("base_rotation", spec.counts.base_rotation, 0);
    count("base_translation", spec.counts.base_translation, 0);
    count("identification", spec.counts.identification, 3);
    count("validation", spec.counts.validation, 0);
    count("line", spec.counts.line, 0);
    count("locked", spec.counts.locked, 0);
    if (p["line_length"]) {
      spec.line_length = as_double(p["line_length"], file, "pose_sets.line_length");
      PMCAL_THROW_UNLESS(spec.line_length > 0, InputError,
                         "{}: 'pose_sets.line_length' must be positive",
                         where(file, p["line_length"]));
    }
    if (p["line_axis"]) {
      const std::string axis = as_string(p["line_axis"], file, "pose_sets.line_axis");
      const auto& names = spec.model->pose_names();
      const auto it = std::find(names.begin(), names.end(), axis);
      PMCAL_THROW_UNLESS(it != names.end(), InputError,
                         "{}: 'pose_sets.line_axis' must be a pose coordinate of '{}', got '{}'",
                         where(file, p["line_axis"]), spec.model->name(), axis);
      spec.line_axis = static_cast<int>(it - names.begin());
    }
    for (const char* key : {"validation", "line"}) {
      const int v = std::string(key) == "line" ? spec.counts.line : spec.counts.validation;
      PMCAL_THROW_UNLESS(v == 0 || v >= 2, InputError,
                         "{}: 'pose_sets.{}' must be 0 or at least 2, got {}",
                         where(file, p[key] ? p[key] : p), key, v);
    }
    PMCAL_THROW_UNLESS(
        spec.counts.locked == 0 || spec.counts.locked >= 2, InputError,
        "{}: 'pose_sets.locked' must be 0 or at least 2 (poses per locked value), got {}",
        where(file, p), spec.counts.locked);
  }
  if (const YAML::Node m = doc["measurement"]) {
    const std::string v = as_string(m, file, "measurement");
    PMCAL_THROW_UNLESS(v == "images" || v == "direct", InputError,
                       "{}: field 'measurement' must be 'images' or 'direct', got '{}'",
                       where(file, m), v);
    spec.images = v == "images";
  }
  if (const YAML::Node n = doc["noise"]; n && !(n.IsScalar() && n.Scalar() == "matched"))
    spec.noise = parse_noise(n, file, "noise");
  return spec;
}

void add_method_pose_sets(SessionSpec& spec, const Method& method, const std::string& where) {
  for (const std::string& kind : method.pose_sets()) {
    PMCAL_THROW_UNLESS(kind == pose_set_kinds::kLockedActuators, InputError,
                       "{}: method '{}' asks for pose sets of kind '{}', which sessions cannot make "
                       "(known: {})",
                       where, method.name(), kind, pose_set_kinds::kLockedActuators);
    PMCAL_THROW_UNLESS(spec.counts.locked >= 2, InputError,
                       "{}: method '{}' needs the locked sets: 'pose_sets.locked' must be at least 2",
                       where, method.name());
    spec.pose_set_kinds.insert(kind);
  }
}

namespace {

/// Whether the legs observer can measure the lines of leg `leg`'s rods in the image at
/// joint values q, as its own visibility stage predicts it from the nominal geometry and
/// the camera pose (search_limbs on an empty image): each rod searchable, at least half
/// of its limb stations in view and not hidden (by the board or a crossing rod), and no
/// parallel rod within the edge search's reach (the observer then keeps the direction
/// only: which limb is whose cannot be told, so neither is the line's position).
/// Prediction error allowed for (px): the nominal geometry is millimetres off.
constexpr double kMarginPx = 3.0;

bool leg_lines_measurable(const SessionSpec& spec, const Eigen::VectorXd& q, int leg,
                          const cv::Mat& blank) {
  const MechanismModel& model = *spec.model;
  const Eigen::VectorXd xi = spec.nominal.values();
  Eigen::VectorXd X;
  try {
    X = model.dkm(xi, q);
  } catch (const Error&) {
    return false;
  }
  legs::SceneView scene;
  scene.camera = spec.camera;
  scene.f = 0.5 * (spec.camera.K(0, 0) + spec.camera.K(1, 1));
  const std::vector<Rod> rods = model.legs(xi, X);
  for (const Rod& rod : rods) {
    legs::PredictedRod p;
    p.A = spec.setup.X_CB * rod.A;
    p.B = spec.setup.X_CB * rod.B;
    p.L = (p.B - p.A).norm();
    p.u = (p.B - p.A) / p.L;
    p.r = rod.radius;
    scene.rods.push_back(p);
  }
  scene.X_CT = spec.setup.X_CB * model.end_effector(xi, X) * spec.setup.X_ET;
  scene.board_min = spec.board.top_left_T();
  scene.board_max = scene.board_min + spec.board.size();
  int seen = 0;
  for (std::size_t k = 0; k < rods.size(); ++k) {
    if (rods[k].leg != leg) continue;
    const legs::PredictedRod& rod = scene.rods[k];
    double t0 = 0, t1 = 0;
    if (legs::rod_view(rod, t0, t1) != legs::RodView::kSearchable) return false;
    Eigen::Vector3d h[2];
    legs::limb_planes(rod.A, rod.u, rod.r, h[0], h[1]);
    const auto a = spec.camera.project(rod.A + t0 * rod.u), b = spec.camera.project(rod.A + t1 * rod.u);
    if (!a || !b) return false;
    const int samples =
        std::clamp(static_cast<int>((*a - *b).norm() / legs::kSampleSpacingPx), 10, 120);
    const legs::LimbSearch ls = legs::search_limbs(scene, k, blank, h, t0, t1, samples);
    if (2 * ls.unhidden < ls.total || ls.parallel_beside) return false;
    // No other rod within reach of the edge search either, so that a prediction a few px
    // off (nominal geometry, approximate camera pose) still finds this rod's own limbs.
    int clear = 0;
    for (std::size_t s = 0; s < ls.usable.size(); ++s)
      clear += ls.usable[s] && ls.clear_px[s] >= legs::kSearchPx + 2 + kMarginPx;
    if (2 * clear < ls.total) return false;
    ++seen;
  }
  return seen > 0;
}

}  // namespace

std::vector<Sample> session_joints(const SessionSpec& spec) {
  const MechanismModel& model = *spec.model;
  const ParameterSet& truth = spec.truth;
  const PoseBox box = model.workspace_box();
  const Eigen::VectorXd centre = (box.lower + box.upper) / 2;
  std::vector<Sample> samples;
  const auto add = [&](const Eigen::VectorXd& q, const std::string& set) {
    Sample s;
    s.q = q;
    s.set = set;
    samples.push_back(std::move(s));
  };
  // Rotation set: the last pose coordinate (for the I4, T) varies.
  const int rotation = model.pose_dim() - 1;
  if (spec.counts.base_rotation > 0)
    for (const auto& q : rotation_set(model, truth, centre, rotation, spec.counts.base_rotation))
      add(q, std::string(sets::kBaseRotation));
  if (spec.counts.base_translation > 0)
    for (const auto& q : equal_displacement_set(
             model, truth, centre, 0.8 * (box.upper[0] - box.lower[0]), spec.counts.base_translation))
      add(q, std::string(sets::kBaseTranslation));
  std::mt19937_64 rng(spec.seed);
  for (const auto& X : sample_workspace(model, truth, spec.counts.identification, rng))
    add(model.ikm(truth.values(), X), std::string(sets::kIdentification));
  if (spec.counts.validation > 0)
    for (const auto& X : sample_workspace(model, truth, spec.counts.validation, rng))
      add(model.ikm(truth.values(), X), std::string(sets::kValidation));
  // Table III: poses along a straight line of one pose coordinate (by default the first: for the
  // I4, x_B).
  for (int k = 0; k < spec.counts.line; ++k) {
    Eigen::VectorXd X = centre;
    X[spec.line_axis] += spec.line_length * (static_cast<double>(k) / (spec.counts.line - 1) - 0.5);
    add(ikm_within_strokes(model, truth, X), std::string(sets::kLine));
  }
  // The locked sets: poses where the locked leg's rod lines can be measured.
  // (Without a camera, as in sessions made in code for the direct path, as they come.)
  const cv::Mat blank = spec.camera.width > 0 && spec.camera.height > 0
                            ? cv::Mat(spec.camera.height, spec.camera.width, CV_8UC1, cv::Scalar(0))
                            : cv::Mat();
  if (spec.counts.locked > 0 && spec.pose_set_kinds.count(pose_set_kinds::kLockedActuators))
    for (int a = 0; a < model.num_actuators(); ++a)
      for (double offset : {-0.15, 0.15})
        for (const auto& q : locked_actuator_set(
                 model, truth, centre, a, offset, spec.counts.locked,
                 blank.empty() ? LockedPoseFilter{}
                               : [&](const Eigen::VectorXd& q) {
                                   return leg_lines_measurable(spec, q, a, blank);
                                 }))
          add(q, locked_set_name(a + 1));
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k].image = fmt::format("{:04}.png", k);
  return samples;
}

std::vector<Sample> true_observations(const SessionSpec& spec, const std::vector<Sample>& joints,
                                      const NoiseLevels& sigma) {
  std::vector<Sample> out;
  out.reserve(joints.size());
  for (const Sample& j : joints) {
    Sample s = observe(*spec.model, spec.truth.values(), spec.setup, j.q, j.set, sigma);
    s.image = j.image;
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<Sample> direct_observations(const SessionSpec& spec, const std::vector<Sample>& joints,
                                        const NoiseLevels& noise, std::uint64_t seed) {
  std::vector<Sample> out = true_observations(spec, joints, noise);
  std::mt19937_64 rng(seed);
  for (Sample& s : out) add_noise(s, noise, rng);
  return out;
}

void check_visibility(const SessionSpec& spec, const fs::path& file) {
  const MechanismModel& model = *spec.model;
  const Eigen::VectorXd xi = spec.truth.values();
  const PoseBox box = model.workspace_box();
  std::vector<Eigen::VectorXd> poses = {(box.lower + box.upper) / 2};
  std::mt19937_64 rng(7);
  for (const auto& X : sample_workspace(model, spec.truth, 8, rng)) poses.push_back(X);
  const auto inside = [&](const Eigen::Vector3d& p_B) {
    const auto px = spec.camera.project(spec.setup.X_CB * p_B);
    return px && (*px)[0] >= 0 && (*px)[1] >= 0 && (*px)[0] < spec.camera.width &&
           (*px)[1] < spec.camera.height;
  };
  std::vector<int> seen;
  int board_seen = 0;
  for (const auto& X : poses) {
    const std::vector<Rod> rods = model.legs(xi, X);
    seen.resize(rods.size(), 0);
    for (std::size_t k = 0; k < rods.size(); ++k)
      seen[k] += inside(rods[k].A) && inside(rods[k].B)
                     ? 1
                     : (inside((rods[k].A + rods[k].B) / 2) ? 1 : 0);
    board_seen += inside(model.end_effector(xi, X) * spec.setup.X_ET.translation());
  }
  int rods_seen = 0;
  std::string unseen;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    if (seen[k] > 0)
      ++rods_seen;
    else
      unseen += fmt::format("{}{}", unseen.empty() ? "" : ", ", k);
  }
  PMCAL_THROW_UNLESS(
      rods_seen > 0, InputError,
      "{}: the camera (field 'camera_pose') sees none of the {} rods of '{}' at the workspace "
      "centre or any of 8 workspace poses",
      file.string(), seen.size(), model.name());
  PMCAL_THROW_UNLESS(
      board_seen > 0, InputError,
      "{}: the camera (field 'camera_pose') does not see the board origin at any of 9 "
      "workspace poses",
      file.string());
  PMCAL_THROW_UNLESS(
      unseen.empty(), InputError,
      "{}: the camera (field 'camera_pose') never sees rod(s) {} of '{}' over 9 workspace poses",
      file.string(), unseen, model.name());
}

void render_images(const SessionSpec& spec, const std::vector<Sample>& joints, const fs::path& dir,
                   int threads) {
  fs::create_directories(dir);
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex mutex;
  const auto work = [&] {
    for (std::size_t k = next++; k < joints.size(); k = next++) {
      try {
        throw_if_interrupted();
        Scene scene;
        scene.model = spec.model.get();
        scene.xi = spec.truth.values();
        scene.q = joints[k].q;
        scene.setup = spec.setup;
        scene.camera = spec.camera;
        scene.board = spec.board;
        RenderOptions options = spec.render;
        options.seed = spec.render.seed * 1000003ull + k;
        const Rendering r = render(scene, options);
        std::vector<uchar> png;
        PMCAL_THROW_UNLESS(cv::imencode(".png", r.image, png), Error, "cannot encode image '{}'",
                           joints[k].image);
        write_file_atomically(
            dir / joints[k].image,
            std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = joints.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

MeasuredNoise measure_noise(const std::vector<Sample>& observed, const std::vector<Sample>& truth) {
  MeasuredNoise m;
  std::vector<double> ep, ea, eu, em;  // squared errors per sample
  for (std::size_t k = 0; k < observed.size() && k < truth.size(); ++k) {
    const Sample& o = observed[k];
    const Sample& t = truth[k];
    assert(o.image == t.image);
    if (t.board) {
      if (!o.board) {
        ++m.boards_missing;
      } else {
        const Eigen::Vector3d dp = o.board->X_CT.translation() - t.board->X_CT.translation();
        const Eigen::AngleAxisd dw(
            Eigen::Matrix3d(o.board->X_CT.linear() * t.board->X_CT.linear().transpose()));
        ep.push_back(dp.squaredNorm());
        ea.push_back(dw.angle() * dw.angle());
        m.board_position_bias += dp;
        ++m.boards;
      }
    }
    for (const RodObservation& tr : t.rods) {
      const RodObservation* found = nullptr;
      for (const RodObservation& r : o.rods)
        if (r.rod == tr.rod) found = &r;
      if (!found) {
        ++m.rods_missing;
        continue;
      }
      const Eigen::Vector3d u = found->u_C.normalized();
      const double angle = std::atan2(u.cross(tr.u_C).norm(), u.dot(tr.u_C));
      eu.push_back(angle * angle);
      ++m.rods;
      if (found->m_C && tr.m_C) {
        const Eigen::Vector3d p_o = u.cross(*found->m_C), p_t = tr.u_C.cross(*tr.m_C);
        Eigen::Vector3d d = p_o - p_t;
        d -= d.dot(tr.u_C) * tr.u_C;
        em.push_back(d.squaredNorm());
      }
    }
  }
  // Per axis: three axes for the board, the two across the rod for the lines.
  const auto robust = [](std::vector<double> v, double dof, int* outliers) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    const double sigma = std::sqrt(v[v.size() / 2] / (dof == 3 ? 2.366 : 1.386));
    if (outliers)
      for (double e : v) *outliers += e > 25 * sigma * sigma * dof;
    return sigma;
  };
  const auto plain = [](const std::vector<double>& v, double dof) {
    double s = 0;
    for (double e : v) s += e;
    return v.empty() ? 0.0 : std::sqrt(s / (dof * static_cast<double>(v.size())));
  };
  m.levels = {robust(ep, 3, &m.board_outliers), robust(ea, 3, nullptr),
              robust(eu, 2, &m.rod_outliers), robust(em, 2, nullptr)};
  m.rms = {plain(ep, 3), plain(ea, 3), plain(eu, 2), plain(em, 2)};
  if (m.boards > 0) m.board_position_bias /= m.boards;
  return m;
}

void write_session_dataset(const SessionSpec& spec, const std::vector<Sample>& samples,
                           const std::vector<Sample>& truth, const fs::path& dir,
                           bool with_images) {
  fs::create_directories(dir / "truth");
  write_camera(dir / "camera.yaml", spec.camera);
  Dataset data;
  data.mechanism = spec.model->name();
  data.samples = samples;
  data.camera_file = dir / "camera.yaml";
  data.board = spec.board.text();
  if (with_images) data.image_dir = dir / "images";
  // The truth first: a dataset of the true robot seen by an ideal camera.
  Dataset true_data = data;
  true_data.samples = truth;
  true_data.image_dir.reset();
  write_dataset(true_data, dir / "truth", spec.truth);
  const auto pose_yaml = [](const char* name, const Eigen::Isometry3d& X) {
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(X.linear()));
    const Eigen::Vector3d r = aa.angle() * aa.axis(), t = X.translation();
    return fmt::format(
        "{}:\n  rotation_vector: [{}, {}, {}]  # rad\n  translation: [{}, {}, {}]  # m\n"
        "  matrix: [{}]  # 4x4, row-major\n",
        name, format_double(r[0]), format_double(r[1]), format_double(r[2]), format_double(t[0]),
        format_double(t[1]), format_double(t[2]), [&] {
          std::string m;
          for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
              m += (m.empty() ? "" : ", ") + format_double(X.matrix()(i, j));
          return m;
        }());
  };
  write_file_atomically(
      dir / "truth" / "setup.yaml",
      "# The simulated placement of the camera and the board (never read by pmcal)\n" +
          pose_yaml("X_CB", spec.setup.X_CB) + pose_yaml("X_ET", spec.setup.X_ET) +
          fmt::format("seed: {}\n", spec.seed));
  write_dataset(data, dir, spec.nominal);
}

}  // namespace pmcal
