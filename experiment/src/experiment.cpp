#include "pmcal/experiment/experiment.hpp"

#include <ceres/version.h>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core/version.hpp>
#include <thread>

#include "pmcal/identification/calibrate.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/identification/error_term.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/identification/legs_four_step.hpp"
#include "pmcal/vision/observe.hpp"
#include "pmcal/core/so3.hpp"
#include "package_report.hpp"
#include "report.hpp"
#include "yaml_fields.hpp"

#ifndef PMCAL_VERSION
#define PMCAL_VERSION "unknown"
#endif

namespace pmcal {

namespace fs = std::filesystem;
using json = nlohmann::json;
using internal::as_double;
using internal::as_int;
using internal::as_string;
using internal::where;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// SplitMix64: the seed of trial `index` from the campaign seed.
std::uint64_t trial_seed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + index + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

const std::set<std::string>& experiment_fields() {
  static const std::set<std::string> f = {"methods",      "proposed",     "trials",
                                          "noise_scales", "noise_scaled", "image_threads"};
  return f;
}

/// Reads the experiment's own fields into `c` and checks the methods (loading their plugins).
void read_experiment_fields(const PluginLoader& loader, const YAML::Node& doc, const fs::path& file,
                            ExperimentConfig& c) {
  if (const YAML::Node m = doc["methods"]) {
    PMCAL_THROW_UNLESS(m.IsSequence() && m.size() > 0, InputError,
                       "{}: field 'methods' must be a non-empty list", where(file, m));
    c.methods.clear();
    for (const auto& n : m) c.methods.push_back(as_string(n, file, "methods"));
  }
  if (doc["proposed"]) c.proposed = as_string(doc["proposed"], file, "proposed");
  if (doc["trials"]) c.trials = as_int(doc["trials"], file, "trials", 0);
  if (doc["image_threads"])
    c.image_threads = as_int(doc["image_threads"], file, "image_threads", 0);
  if (const YAML::Node n = doc["noise_scales"]) {
    PMCAL_THROW_UNLESS(n.IsSequence() && n.size() > 0, InputError,
                       "{}: field 'noise_scales' must be a non-empty list of factors",
                       where(file, n));
    c.noise_scales.clear();
    for (const auto& v : n) {
      c.noise_scales.push_back(as_double(v, file, "noise_scales"));
      PMCAL_THROW_UNLESS(c.noise_scales.back() >= 0, InputError,
                         "{}: 'noise_scales' must not be negative", where(file, v));
    }
  }
  if (const YAML::Node n = doc["noise_scaled"]) {
    c.noise_scaled = as_string(n, file, "noise_scaled");
    PMCAL_THROW_UNLESS(
        c.noise_scaled == "all" || c.noise_scaled == "legs" || c.noise_scaled == "boards",
        InputError, "{}: field 'noise_scaled' must be all, legs or boards, got '{}'",
        where(file, n), c.noise_scaled);
  }
  c.noise_matched =
      c.session.images &&
      (!doc["noise"] || (doc["noise"].IsScalar() && doc["noise"].Scalar() == "matched"));
  PMCAL_THROW_UNLESS(
      c.session.images || !doc["noise"] || doc["noise"].IsMap(), InputError,
      "{}: 'noise: matched' needs 'measurement: images' (the noise is matched to the "
      "observers of trial 0); give the four levels for direct measurement",
      where(file, doc["noise"]));
  std::set<std::string> seen;
  for (const std::string& m : c.methods) {
    const YAML::Node node = doc["methods"] ? doc["methods"] : doc;
    PMCAL_THROW_UNLESS(seen.insert(m).second, InputError, "{}: method '{}' is listed twice",
                       where(file, node), m);
    if (m == "legs4") {
      PMCAL_THROW_UNLESS(
          c.session.model->name() == "i4", InputError,
          "{}: method 'legs4' (the paper's four-step legs procedure) is for the I4 only, "
          "not '{}'",
          where(file, node), c.session.model->name());
      PMCAL_THROW_UNLESS(
          c.session.counts.locked >= 2, InputError,
          "{}: method 'legs4' needs the locked sets: 'pose_sets.locked' must be at least 2",
          where(file, node));
      continue;
    }
    try {
      (void)load_method(loader, m);
    } catch (const Error& e) {
      throw InputError(
          fmt::format("{}: unknown method '{}' in 'methods': {}", where(file, node), m, e.what()));
    }
  }
  PMCAL_THROW_UNLESS(seen.count(c.proposed), InputError,
                     "{}: the proposed method '{}' (field 'proposed') is not one of 'methods'",
                     where(file, doc["proposed"] ? doc["proposed"] : doc), c.proposed);
}

}  // namespace

fs::path default_experiment_file() { return pmcal_data_file("experiments/default.yaml"); }

const std::string& default_experiment_text() {
  static const std::string text = read_text_file(default_experiment_file());
  return text;
}

ExperimentConfig default_experiment(const PluginLoader& loader) {
  ExperimentConfig c;  // c.file stays empty: results.json says "the default experiment"
  c.text = default_experiment_text();
  const fs::path file = default_experiment_file();
  YAML::Node doc;
  try {
    doc = YAML::Load(c.text);
  } catch (const YAML::Exception& e) {
    throw InputError(
        fmt::format("{}:{}: not valid YAML: {}", file.string(), e.mark.line + 1, e.msg));
  }
  PMCAL_THROW_UNLESS(doc.IsMap(), InputError, "{}: an experiment configuration must be a YAML map",
                     file.string());
  c.session = parse_session(loader, doc, file, experiment_fields());
  read_experiment_fields(loader, doc, file, c);
  return c;
}

ExperimentConfig read_experiment_config(const PluginLoader& loader, const fs::path& file) {
  ExperimentConfig c;
  c.file = file;
  c.text = read_text_file(file);
  YAML::Node doc;
  try {
    doc = YAML::Load(c.text);
  } catch (const YAML::Exception& e) {
    throw InputError(
        fmt::format("{}:{}: not valid YAML: {}", file.string(), e.mark.line + 1, e.msg));
  }
  PMCAL_THROW_UNLESS(doc.IsMap(), InputError, "{}: an experiment configuration must be a YAML map",
                     file.string());
  c.session = parse_session(loader, doc, file, experiment_fields());
  read_experiment_fields(loader, doc, file, c);
  return c;
}

std::vector<Combination> compared_combinations(const std::string& mechanism,
                                               const IdentifiabilityReport* report) {
  // Those the mechanism's package names (its report.yaml), else the identifiable ones.
  std::vector<Combination> named = internal::package_report(mechanism).compared_combinations;
  if (!named.empty()) return named;
  return report ? report->identifiable : std::vector<Combination>{};
}

namespace {

std::vector<std::string> parameter_names(const ParameterSet& g) {
  std::vector<std::string> names;
  for (const auto& i : g.info()) names.push_back(i.name);
  return names;
}

/// What a trial needs, shared read-only by the threads.
struct Campaign {
  const ExperimentConfig* config = nullptr;
  const MechanismModel* model = nullptr;
  std::vector<std::string> names;
  std::vector<Combination> combinations;
  std::map<std::string, std::vector<std::shared_ptr<const ErrorTerm>>> terms;
  std::vector<Sample> joints;

  Eigen::VectorXd values(const ParameterSet& g) const {
    Eigen::VectorXd v(static_cast<Eigen::Index>(combinations.size()));
    for (std::size_t k = 0; k < combinations.size(); ++k)
      v[static_cast<Eigen::Index>(k)] = combinations[k].vector(names).dot(g.values());
    return v;
  }
  /// Standard deviations of the combinations from an identification's covariance.
  Eigen::VectorXd sds(const Identification& id) const {
    Eigen::MatrixXd C(static_cast<Eigen::Index>(combinations.size()),
                      static_cast<Eigen::Index>(id.estimated.size()));
    for (std::size_t k = 0; k < combinations.size(); ++k) {
      const Eigen::VectorXd c = combinations[k].vector(names);
      for (std::size_t i = 0; i < id.estimated.size(); ++i)
        C(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) =
            c[static_cast<Eigen::Index>(id.estimated[i])];
    }
    Eigen::VectorXd sd = (C * id.covariance * C.transpose()).diagonal().cwiseSqrt();
    // A combination along a direction the data do not see is not identified: no sd.
    for (const Combination& n : id.identifiability.unidentifiable) {
      const Eigen::VectorXd d = n.vector(names).normalized();
      for (std::size_t k = 0; k < combinations.size(); ++k) {
        const Eigen::VectorXd c = combinations[k].vector(names).normalized();
        if (std::abs(c.dot(d)) > 1e-6) sd[static_cast<Eigen::Index>(k)] = std::numeric_limits<double>::quiet_NaN();
      }
    }
    return sd;
  }
};

json vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}
json vec3(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

/// The camera pose and board offset that best explain the board poses of `samples`
/// with geometry `xi` fixed: Gauss-Newton on X_CT = X_CB X_BE(DKM(q)) X_ET, each pose
/// whitened by its standard deviations, from initial_setup(). Every geometry is
/// validated with its own best placement, so that the gaps compare geometries only.
Setup fit_setup(const MechanismModel& model, const Eigen::VectorXd& xi,
                const std::vector<const Sample*>& samples) {
  FrameUnknowns u;
  u.reference = initial_setup(model, xi, samples);
  std::vector<Eigen::Isometry3d> X_BE;
  std::vector<const BoardObservation*> boards;
  for (const Sample* s : samples)
    if (s->board) {
      X_BE.push_back(model.end_effector(xi, model.dkm(xi, s->q)));
      boards.push_back(&*s->board);
    }
  const auto residuals = [&](const Eigen::VectorXd& nu) {
    const Setup setup = u.at(nu);
    Eigen::VectorXd r(6 * static_cast<Eigen::Index>(boards.size()));
    for (std::size_t k = 0; k < boards.size(); ++k) {
      const Eigen::Isometry3d X = setup.X_CB * X_BE[k] * setup.X_ET;
      const auto& b = *boards[k];
      r.segment<3>(6 * static_cast<Eigen::Index>(k)) =
          (X.translation() - b.X_CT.translation()).cwiseQuotient(b.sigma.head<3>());
      r.segment<3>(6 * static_cast<Eigen::Index>(k) + 3) =
          log_so3(X.linear() * b.X_CT.linear().transpose()).cwiseQuotient(b.sigma.tail<3>());
    }
    return r;
  };
  // Levenberg-Marquardt. The board offset and the camera position along an axis
  // the end-effector never turns about are one unknown: the damping holds it.
  Eigen::VectorXd nu = Eigen::VectorXd::Zero(12);
  Eigen::VectorXd r = residuals(nu);
  double cost = r.squaredNorm(), lambda = -1;
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::MatrixXd J(r.size(), 12);
    for (int j = 0; j < 12; ++j) {
      Eigen::VectorXd plus = nu, minus = nu;
      plus[j] += 1e-7;
      minus[j] -= 1e-7;
      J.col(j) = (residuals(plus) - residuals(minus)) / 2e-7;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    if (lambda < 0) lambda = 1e-4 * JtJ.diagonal().maxCoeff();
    bool accepted = false;
    for (int attempt = 0; attempt < 20 && !accepted; ++attempt) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal().array() += lambda;
      const Eigen::VectorXd step = -A.ldlt().solve(g);
      const Eigen::VectorXd r_new = residuals(nu + step);
      if (r_new.allFinite() && r_new.squaredNorm() < cost) {
        nu += step;
        r = r_new;
        const double previous = cost;
        cost = r.squaredNorm();
        lambda = std::max(lambda / 10, 1e-12 * JtJ.diagonal().maxCoeff());
        accepted = true;
        if (previous - cost < 1e-12 * previous) iteration = 1000;
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) break;
  }
  return u.at(nu);
}

/// Gaps, straightness and held-out prediction of geometry `xi` seen with `setup`.
void validate(const Campaign& c, const Eigen::VectorXd& xi, const Setup& setup,
              const std::vector<Sample>& samples, bool detail, json& out) {
  const Eigen::Vector3d p_ET = setup.X_ET.translation();
  const bool has_validation = !select(samples, sets::kValidation).empty();
  const std::string set(has_validation ? sets::kValidation : sets::kIdentification);
  const DisplacementGaps g = displacement_gaps(*c.model, xi, samples, set, p_ET);
  out["gap_mean"] = g.stats.mean;
  out["gap_rms"] = g.stats.rms;
  out["gap_max"] = g.stats.max_abs;
  if (select(samples, sets::kLine).size() >= 3)
    out["straightness"] = straightness(*c.model, xi, samples, sets::kLine, p_ET).rms;
  if (has_validation) {
    const PredictionErrors p =
        prediction_errors(*c.model, xi, samples, setup.X_CB.inverse(), sets::kValidation, p_ET);
    out["prediction_rms"] = p.stats.rms;
    if (detail) {
      json rows = json::array();
      std::map<std::string, const Sample*> by_image;
      for (const Sample& s : samples) by_image[s.image] = &s;
      for (const auto& s : p.samples)
        rows.push_back({{"image", s.image},
                        {"X", vec(c.model->dkm(xi, by_image.at(s.image)->q))},
                        {"p_BT", vec3(s.predicted_p_BT)},
                        {"error", vec3(s.measured_p_BT - s.predicted_p_BT)}});
      out["prediction"] = rows;
    }
  }
  if (detail) {
    json gaps = json::array();
    for (const auto& p : g.pairs) gaps.push_back(p.gap);
    out["gaps"] = gaps;
  }
}

std::vector<const Sample*> pointers(const std::vector<Sample>& samples) {
  std::vector<const Sample*> out;
  for (const Sample& s : samples) out.push_back(&s);
  return out;
}

json run_method(const Campaign& c, const std::string& method, const std::vector<Sample>& samples,
                bool detail, bool checked) {
  const ExperimentConfig& cfg = *c.config;
  const ParameterSet& nominal = cfg.session.nominal;
  json out;
  try {
    if (method == "legs4") {
      const FourStepResult r = legs_four_step(*c.model, nominal, samples);
      out["combinations"] = vec(c.values(r.geometry));
      validate(c, r.geometry.values(),
               fit_setup(*c.model, r.geometry.values(), select(samples, sets::kIdentification)),
               samples, detail, out);
    } else {
      const Identification id =
          checked ? calibrate(*c.model, nominal, samples, c.terms.at(method)).identification
                  : identify_terms(*c.model, nominal, samples, c.terms.at(method));
      out["combinations"] = vec(c.values(id.geometry));
      out["sd"] = vec(c.sds(id));
      out["variance_factor"] = id.variance_factor;
      validate(c, id.geometry.values(),
               fit_setup(*c.model, id.geometry.values(), select(samples, sets::kIdentification)),
               samples, detail, out);
      if (detail) out["singular_values"] = vec(id.identifiability.singular_values);
    }
  } catch (const Error& e) {
    out = json{{"error", e.what()}};
  }
  return out;
}

json run_trial(const Campaign& c, int index, int level, double scale,
               const std::vector<Sample>& samples, const std::string& measurement, bool detail) {
  const ExperimentConfig& cfg = *c.config;
  json t;
  t["trial"] = index;
  t["level"] = level;
  t["scale"] = scale;
  t["measurement"] = measurement;
  for (const char* which : {"nominal", "true"}) {
    const ParameterSet& g =
        std::string(which) == "nominal" ? cfg.session.nominal : cfg.session.truth;
    json e;
    e["combinations"] = vec(c.values(g));
    try {
      validate(c, g.values(),
               fit_setup(*c.model, g.values(), select(samples, sets::kIdentification)), samples,
               detail, e);
    } catch (const Error& err) {
      e["error"] = err.what();
    }
    t[which] = e;
  }
  json methods;
  // The image trial goes through calibrate()'s checks; the direct trials, whose pose
  // sets were checked at the truth, through the fast path.
  // (calibrate()'s reference check copies the first identification image's rods to
  // 100 poses, which fails when the observers missed that image's rods: trial 0 too
  // takes the fast path, its pose sets being those checked at the truth.)
  const bool checked = false;
  for (const std::string& m : cfg.methods) methods[m] = run_method(c, m, samples, detail, checked);
  t["methods"] = methods;
  return t;
}

json noise_json(const NoiseLevels& n) {
  return {{"board_position", n.board_position},
          {"board_angle", n.board_angle},
          {"leg_direction", n.leg_direction},
          {"leg_moment", n.leg_moment}};
}
NoiseLevels scaled(const NoiseLevels& n, double s, const std::string& which) {
  const double b = which == "legs" ? 1.0 : s, l = which == "boards" ? 1.0 : s;
  return {n.board_position * b, n.board_angle * b, n.leg_direction * l, n.leg_moment * l};
}

/// Progress on stderr: a bar on a terminal, otherwise a line every 10%.
class Progress {
 public:
  Progress(std::ostream* log, bool bar, int total)
      : log_(log), bar_(bar), total_(total), t0_(Clock::now()) {}
  void tick() {
    const int done = ++done_;
    if (!log_ || total_ == 0) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const double s = seconds_since(t0_);
    if (bar_) {
      const int width = 30, filled = width * done / total_;
      *log_ << fmt::format("\r  trials [{}{}] {}/{}  {:.0f} s, ~{:.0f} s left ",
                           std::string(filled, '#'), std::string(width - filled, '.'), done, total_,
                           s, done > 0 ? s * (total_ - done) / done : 0.0)
            << std::flush;
      if (done == total_) *log_ << '\n';
    } else if (done == total_ || (10 * done) / total_ != (10 * (done - 1)) / total_) {
      *log_ << fmt::format("  trials: {}/{} done, {:.0f} s\n", done, total_, s) << std::flush;
    }
  }

 private:
  std::ostream* log_;
  bool bar_;
  int total_;
  std::atomic<int> done_{0};
  std::mutex mutex_;
  Clock::time_point t0_;
};

/// Copies a file atomically (a PNG into the report).
void copy_atomically(const fs::path& from, const fs::path& to) {
  write_file_atomically(to, read_text_file(from));
}

}  // namespace

std::string run_experiment(const PluginLoader& loader, const ExperimentConfig& config_in,
                           const ExperimentOptions& options) {
  const auto t_start = Clock::now();
  ExperimentConfig config = config_in;
  if (options.trials) config.trials = *options.trials;
  if (options.seed) config.session.seed = *options.seed;
  PMCAL_THROW_UNLESS(options.shards >= 1 && options.shard >= 1 && options.shard <= options.shards,
                     InputError, "--shard {}/{}: expected K/N with 1 <= K <= N", options.shard,
                     options.shards);
  const SessionSpec& spec = config.session;
  const int threads =
      options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  std::ostream* log = options.log;
  const fs::path config_name =
      config.file.empty() ? fs::path("(built-in default experiment)") : config.file;

  // Everything that can be refused is checked before any long work.
  check_visibility(spec, config_name);
  Campaign c;
  c.config = &config;
  c.model = spec.model.get();
  c.names = parameter_names(spec.nominal);
  for (const std::string& m : config.methods)
    if (m != "legs4") c.terms[m] = load_method(loader, m);
  c.joints = session_joints(spec);
  fs::create_directories(options.report_dir);

  json results;
  results["pmcal_version"] = PMCAL_VERSION;
  results["opencv_version"] = CV_VERSION;
  results["ceres_version"] = CERES_VERSION_STRING;
  json cfg;
  cfg["file"] = config.file.string();
  cfg["text"] = config.text;
  cfg["mechanism"] = spec.model->name();
  cfg["methods"] = config.methods;
  cfg["proposed"] = config.proposed;
  cfg["trials"] = config.trials;
  cfg["noise_scales"] = config.noise_scales;
  cfg["noise_scaled"] = config.noise_scaled;
  cfg["seed"] = spec.seed;
  cfg["measurement"] = spec.images ? "images" : "direct";
  cfg["pose_counts"] = {{"base_rotation", spec.counts.base_rotation},
                        {"base_translation", spec.counts.base_translation},
                        {"identification", spec.counts.identification},
                        {"validation", spec.counts.validation},
                        {"line", spec.counts.line},
                        {"locked", spec.counts.locked}};
  cfg["line_length"] = spec.line_length;
  cfg["images"] = static_cast<int>(c.joints.size());
  results["config"] = cfg;
  json run;
  run["threads"] = threads;

  // Every method's identification at the truth from exact observations (sigma: `noise`).
  const auto identify_at_truth = [&](const NoiseLevels& noise, json* errors) {
    const std::vector<Sample> exact = true_observations(spec, c.joints, noise);
    std::map<std::string, Identification> out;
    for (const std::string& m : config.methods) {
      if (m == "legs4") continue;
      try {
        out[m] = calibrate(*c.model, spec.truth, exact, c.terms.at(m)).identification;
      } catch (const Error& e) {
        if (errors) (*errors)[m] = {{"error", e.what()}};
      }
    }
    return out;
  };
  // The combinations compared: for the I4 the paper's; otherwise what the first method identifies.
  {
    std::optional<IdentifiabilityReport> reference;
    if (spec.model->name() != "i4") {
      NoiseLevels unit{1e-4, 1e-3, 1e-3, 1e-3};
      const auto at_truth = identify_at_truth(unit, nullptr);
      for (const std::string& m : config.methods)
        if (at_truth.count(m)) {
          reference = at_truth.at(m).identifiability;
          break;
        }
    }
    c.combinations = compared_combinations(spec.model->name(), reference ? &*reference : nullptr);
  }

  // Base noise: trial 0 through the images and the observers, or the configured levels.
  NoiseLevels base = spec.noise;
  json trial0;
  std::vector<std::string> warnings;
  if (spec.images) {
    const auto t0 = Clock::now();
    const fs::path work = options.report_dir / (options.keep_images ? "trial0" : ".trial0-tmp");
    fs::remove_all(work);
    const int image_threads = config.image_threads > 0 ? config.image_threads : threads;
    if (log)
      *log << fmt::format("trial 0: rendering {} images ({} threads)\n", c.joints.size(),
                          image_threads)
           << std::flush;
    render_images(spec, c.joints, work / "images", image_threads);
    const double render_s = seconds_since(t0);
    std::vector<Sample> observed = c.joints;
    ObserveOptions oo;
    oo.overlay_dir = work / "overlay";
    oo.threads = image_threads;
    if (log)
      *log << fmt::format("trial 0: rendered in {:.1f} s; observing\n", render_s) << std::flush;
    const auto t1 = Clock::now();
    const ObserveSummary summary =
        observe_images(loader, *c.model, spec.nominal.values(), spec.camera, spec.board,
                       work / "images", observed, oo);
    const double observe_s = seconds_since(t1);
    const std::vector<Sample> truth = true_observations(spec, c.joints, NoiseLevels{});
    const MeasuredNoise measured = measure_noise(observed, truth);
    if (config.noise_matched) {
      base = measured.levels;
      // A kind of measurement the observers did not make keeps a typical level, said loudly.
      const NoiseLevels typical{1e-4, 5e-4, 1e-3, 1e-3};
      const auto fallback = [&](const char* what, double& level, double value) {
        warnings.push_back(fmt::format(
            "trial 0: the observers measured no {}; the Monte Carlo trials use {} for it", what,
            value));
        level = value;
      };
      if (measured.boards == 0) {
        fallback("board pose (board position noise)", base.board_position, typical.board_position);
        fallback("board pose (board angle noise)", base.board_angle, typical.board_angle);
      }
      if (measured.rods == 0)
        fallback("rod line (direction noise)", base.leg_direction, typical.leg_direction);
      if (base.leg_moment == 0)
        fallback("rod line position (moment noise)", base.leg_moment, typical.leg_moment);
    }
    if (options.keep_images) write_session_dataset(spec, observed, truth, work, true);
    // A sample image and its overlay, for the report.
    for (const Sample& s : observed)
      if (s.set == sets::kIdentification) {
        if (fs::is_regular_file(work / "overlay" / s.image))
          copy_atomically(work / "overlay" / s.image, options.report_dir / "sample_overlay.png");
        copy_atomically(work / "images" / s.image, options.report_dir / "sample_image.png");
        break;
      }
    const auto t2 = Clock::now();
    trial0 = run_trial(c, 0, -1, 1.0, observed, "images", true);
    trial0["observed"] = {{"images", summary.images},
                          {"boards", summary.boards},
                          {"rods", summary.rods},
                          {"missing", summary.missing}};
    trial0["measured_noise"] = noise_json(measured.levels);
    trial0["measured_noise_rms"] = noise_json(measured.rms);
    trial0["measured_outliers"] = {{"boards", measured.board_outliers},
                                   {"rods", measured.rod_outliers}};
    trial0["measured_noise_counts"] = {{"boards", measured.boards},
                                       {"rods", measured.rods},
                                       {"boards_missing", measured.boards_missing},
                                       {"rods_missing", measured.rods_missing}};
    trial0["board_position_bias"] = vec3(measured.board_position_bias);
    if (!options.keep_images) fs::remove_all(work);
    run["image_trial"] = {{"render_seconds", render_s},
                          {"observe_seconds", observe_s},
                          {"calibrate_seconds", seconds_since(t2)},
                          {"images", c.joints.size()}};
    if (log)
      *log << fmt::format(
          "trial 0: {} images rendered in {:.1f} s, observed in {:.1f} s ({} boards, {} rod "
          "lines)\n",
          c.joints.size(), render_s, observe_s, summary.boards, summary.rods);
  }
  for (const auto& w : warnings)
    if (log) *log << "warning: " << w << '\n';
  results["warnings"] = warnings;
  results["base_noise"] = noise_json(base);
  results["noise_source"] =
      spec.images && config.noise_matched ? "matched to the observers of trial 0" : "configured";

  // The Cramer-Rao bounds: each method's covariance at the truth, on exact observations.
  json crb;
  {
    std::map<std::string, Identification> at_truth = identify_at_truth(base, &crb);
    for (auto& [m, id] : at_truth) crb[m] = vec(c.sds(id));
    json singular;
    for (auto& [m, id] : at_truth) singular[m] = vec(id.identifiability.singular_values);
    results["singular_values_at_truth"] = singular;
  }
  results["crb"] = crb;  // at noise scale 1
  json combos = json::array();
  {
    const Eigen::VectorXd t = c.values(spec.truth), n = c.values(spec.nominal);
    for (std::size_t k = 0; k < c.combinations.size(); ++k)
      combos.push_back({{"text", c.combinations[k].text()},
                        {"true", t[static_cast<Eigen::Index>(k)]},
                        {"nominal", n[static_cast<Eigen::Index>(k)]}});
  }
  results["combinations"] = combos;
  json truth_json, nominal_json;
  for (std::size_t i = 0; i < c.names.size(); ++i) {
    truth_json[c.names[i]] = spec.truth.values()[static_cast<Eigen::Index>(i)];
    nominal_json[c.names[i]] = spec.nominal.values()[static_cast<Eigen::Index>(i)];
  }
  results["truth"] = truth_json;
  results["nominal"] = nominal_json;

  // Monte Carlo trials, direct path: index 1 + level * trials + r.
  std::vector<int> mine;
  const int total = static_cast<int>(config.noise_scales.size()) * config.trials;
  for (int i = 1; i <= total; ++i)
    if (i % options.shards == options.shard - 1) mine.push_back(i);
  std::vector<json> trials(mine.size());
  const int detail_index =
      1;  // the first direct trial keeps its details (when there is no image trial)
  {
    Progress progress(log, options.progress_bar, static_cast<int>(mine.size()));
    if (log)
      *log << fmt::format("{} Monte Carlo trials (shard {}/{}) on {} threads\n", mine.size(),
                          options.shard, options.shards, threads)
           << std::flush;
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex mutex;
    const auto work = [&] {
      for (std::size_t k = next++; k < mine.size(); k = next++) {
        try {
          const int i = mine[k];
          const int level = (i - 1) / std::max(1, config.trials);
          const double scale = config.noise_scales[static_cast<std::size_t>(level)];
          const std::vector<Sample> samples =
              direct_observations(spec, c.joints, scaled(base, scale, config.noise_scaled),
                                  trial_seed(spec.seed, static_cast<std::uint64_t>(i)));
          trials[k] =
              run_trial(c, i, level, scale, samples, "direct", !spec.images && i == detail_index);
        } catch (...) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!failure) failure = std::current_exception();
          next = mine.size();
        }
        progress.tick();
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
  }
  json all = json::array();
  if (spec.images && options.shard == 1) all.push_back(trial0);
  for (auto& t : trials) all.push_back(std::move(t));
  results["trials"] = all;
  results["shard"] = {{"index", options.shard}, {"count", options.shards}};
  run["wall_seconds"] = seconds_since(t_start);
  results["run"] = run;
  return internal::write_report(results, options.report_dir, log);
}

std::string merge_experiments(const std::vector<fs::path>& dirs, const fs::path& out,
                              std::ostream* log) {
  PMCAL_THROW_UNLESS(!dirs.empty(), InputError, "--merge: no shard folder given");
  json merged;
  json all = json::array();
  std::set<int> seen;
  int shards = 0;
  std::set<int> shard_indices;
  double wall = 0;
  for (const fs::path& d : dirs) {
    const fs::path file = d / "results.json";
    PMCAL_THROW_UNLESS(fs::is_regular_file(file), InputError, "--merge: '{}' has no results.json",
                       d.string());
    json r;
    try {
      r = json::parse(read_text_file(file));
    } catch (const json::exception& e) {
      throw InputError(
          fmt::format("{}: not a pmcal experiment result: {}", file.string(), e.what()));
    }
    PMCAL_THROW_UNLESS(r.contains("config") && r.contains("trials") && r.contains("shard"),
                       InputError, "{}: not a pmcal experiment result (no config, trials or shard)",
                       file.string());
    json same = r;
    for (const char* k : {"trials", "shard", "run", "summary"}) same.erase(k);
    if (merged.is_null()) {
      merged = same;
      shards = r["shard"]["count"].get<int>();
    } else {
      PMCAL_THROW_UNLESS(
          same == merged, InputError,
          "--merge: '{}' is not a shard of the same campaign as '{}' (configuration, seed or "
          "base noise differ)",
          d.string(), dirs.front().string());
      PMCAL_THROW_UNLESS(r["shard"]["count"].get<int>() == shards, InputError,
                         "--merge: '{}' is shard {}/{}, the others are of {}", d.string(),
                         r["shard"]["index"].get<int>(), r["shard"]["count"].get<int>(), shards);
    }
    PMCAL_THROW_UNLESS(shard_indices.insert(r["shard"]["index"].get<int>()).second, InputError,
                       "--merge: shard {} given twice ('{}')", r["shard"]["index"].get<int>(),
                       d.string());
    if (r.contains("run") && r["run"].contains("wall_seconds"))
      wall += r["run"]["wall_seconds"].get<double>();
    for (const auto& t : r["trials"]) {
      PMCAL_THROW_UNLESS(seen.insert(t["trial"].get<int>()).second, InputError,
                         "--merge: trial {} appears twice", t["trial"].get<int>());
      all.push_back(t);
    }
  }
  PMCAL_THROW_UNLESS(static_cast<int>(shard_indices.size()) == shards, InputError,
                     "--merge: {} of {} shards given; the campaign is incomplete",
                     shard_indices.size(), shards);
  std::sort(all.begin(), all.end(),
            [](const json& a, const json& b) { return a["trial"] < b["trial"]; });
  merged["trials"] = all;
  merged["shard"] = {{"index", 1}, {"count", 1}};
  merged["run"] = {{"merged_from", dirs.size()}, {"wall_seconds_sum", wall}};
  fs::create_directories(out);
  return internal::write_report(merged, out, log);
}

}  // namespace pmcal
