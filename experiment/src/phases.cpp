// The phases of a campaign (run_experiment): checks and set-up, the compared
// combinations, the image trial 0, the figures at the truth (Cramer-Rao bounds),
// and the Monte Carlo trials on the direct path.
#include <ceres/version.h>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <opencv2/core/version.hpp>
#include <thread>

#include "campaign.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/experiment/experiment.hpp"
#include "pmcal/identification/simulate.hpp"
#include "pmcal/vision/observe.hpp"
#include "report.hpp"

#ifndef PMCAL_VERSION
#define PMCAL_VERSION "unknown"
#endif

namespace pmcal {

namespace fs = std::filesystem;
using internal::Campaign;
using internal::Clock;
using internal::json;
using internal::noise_json;
using internal::seconds_since;
using internal::vec;
using internal::vec3;

namespace {

/// What an interrupted campaign keeps in its partial report folder (--resume): one
/// CBOR file per finished trial (exact doubles, NaN included) and the campaign's
/// identity, written atomically.
class TrialStore {
 public:
  TrialStore(fs::path dir, const json& identity, bool resume, std::ostream* log);
  std::optional<json> load(const std::string& name) const;
  void save(const std::string& name, const json& value) const;
  void remove() const;
  int loaded() const { return loaded_; }
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
  mutable std::atomic<int> loaded_{0};
};

TrialStore::TrialStore(fs::path dir, const json& identity, bool resume, std::ostream* log)
    : dir_(std::move(dir)) {
  const fs::path file = dir_ / "campaign.json";
  const std::string text = identity.dump(1) + "\n";
  if (resume && fs::is_regular_file(file)) {
    PMCAL_THROW_UNLESS(read_text_file(file) == text, InputError,
                       "--resume: '{}' is a partial run of another campaign (its configuration, "
                       "seed, trials, shard or pmcal version differ); run without --resume to "
                       "start over",
                       dir_.parent_path().string());
    return;
  }
  if (resume && log)
    *log << "--resume: no interrupted run of this report to resume; starting from the first trial\n";
  fs::remove_all(dir_);
  fs::create_directories(dir_);
  write_file_atomically(file, text);
}

std::optional<json> TrialStore::load(const std::string& name) const {
  const fs::path file = dir_ / (name + ".cbor");
  if (!fs::is_regular_file(file)) return std::nullopt;
  const std::string bytes = read_text_file(file);
  try {
    json value = json::from_cbor(bytes.begin(), bytes.end());
    ++loaded_;
    return value;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("--resume: '{}' is damaged ({}); run without --resume",
                                 file.string(), e.what()));
  }
}

void TrialStore::save(const std::string& name, const json& value) const {
  const std::vector<std::uint8_t> bytes = json::to_cbor(value);
  write_file_atomically(dir_ / (name + ".cbor"),
                        std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void TrialStore::remove() const { fs::remove_all(dir_); }

/// The configuration as results.json records it.
json config_json(const ExperimentConfig& config, int images) {
  const SessionSpec& spec = config.session;
  json cfg;
  cfg["file"] = config.file.string();
  cfg["text"] = config.text;
  cfg["mechanism"] = spec.model->name();
  cfg["methods"] = config.methods;
  cfg["proposed"] = config.proposed;
  cfg["trials"] = config.trials;
  cfg["noise_scales"] = config.noise_scales;
  cfg["noise_scaled"] = config.noise_scaled;
  cfg["scale_sd"] = config.scale_sd;
  cfg["seed"] = spec.seed;
  cfg["measurement"] = spec.images ? "images" : "direct";
  cfg["pose_counts"] = {{"base_rotation", spec.counts.base_rotation},
                        {"base_translation", spec.counts.base_translation},
                        {"identification", spec.counts.identification},
                        {"validation", spec.counts.validation},
                        {"line", spec.counts.line},
                        {"locked", spec.counts.locked}};
  cfg["line_length"] = spec.line_length;
  cfg["images"] = images;
  cfg["published"] = config.published;  // read by the report, also after --merge
  return cfg;
}

/// Every method's identification at the truth from exact observations (sigma:
/// `noise`); methods without covariance are left out. Failures go to `errors`.
std::map<std::string, Identification> identify_at_truth(const Campaign& c, const NoiseLevels& noise,
                                                        json* errors) {
  const SessionSpec& spec = c.config->session;
  const std::vector<Sample> exact = true_observations(spec, c.joints, noise);
  std::map<std::string, Identification> out;
  for (const std::string& m : c.config->methods) {
    const Method& method = *c.methods.at(m);
    if (!method.gives_covariance()) continue;
    try {
      const MethodResult result = method.run(*c.model, spec.truth, exact);
      PMCAL_THROW_UNLESS(result.identification.has_value(), PluginError,
                         "method '{}' says it gives a covariance but returned no identification",
                         m);
      out[m] = *result.identification;
    } catch (const Error& e) {
      if (errors) (*errors)[m] = {{"error", e.what()}};
    }
  }
  return out;
}

/// The combinations compared: those the mechanism's package names (for the I4, the
/// paper's four); otherwise what the first method identifies at the truth.
std::vector<Combination> campaign_combinations(const Campaign& c) {
  const SessionSpec& spec = c.config->session;
  std::vector<Combination> named = compared_combinations(*c.config, nullptr);
  if (!named.empty()) return named;
  const NoiseLevels unit{1e-4, 1e-3, 1e-3, 1e-3};
  const auto at_truth = identify_at_truth(c, unit, nullptr);
  for (const std::string& m : c.config->methods)
    if (at_truth.count(m)) return compared_combinations(*c.config, &at_truth.at(m).identifiability);
  return {};
}

/// The noise levels the observers achieved, with a typical level (and a warning)
/// for a kind of measurement they did not make.
NoiseLevels matched_noise(const MeasuredNoise& measured, std::vector<std::string>& warnings) {
  NoiseLevels base = measured.levels;
  const NoiseLevels typical{1e-4, 5e-4, 1e-3, 1e-3};
  const auto fallback = [&](const char* what, double& level, double value) {
    warnings.push_back(fmt::format(
        "trial 0: the observers measured no {}; the Monte Carlo trials use {} for it", what, value));
    level = value;
  };
  if (measured.boards == 0) {
    fallback("board pose (board position noise)", base.board_position, typical.board_position);
    fallback("board pose (board angle noise)", base.board_angle, typical.board_angle);
  }
  if (measured.rods == 0) fallback("rod line (direction noise)", base.leg_direction, typical.leg_direction);
  if (base.leg_moment == 0)
    fallback("rod line position (moment noise)", base.leg_moment, typical.leg_moment);
  return base;
}

/// Copies a file atomically (a PNG into the report).
void copy_atomically(const fs::path& from, const fs::path& to) {
  write_file_atomically(to, read_text_file(from));
}

/// A sample image and its overlay, for the report.
void copy_sample_image(const std::vector<Sample>& observed, const fs::path& work, const fs::path& report_dir) {
  for (const Sample& s : observed)
    if (s.set == sets::kIdentification) {
      if (fs::is_regular_file(work / "overlay" / s.image))
        copy_atomically(work / "overlay" / s.image, report_dir / "sample_overlay.png");
      copy_atomically(work / "images" / s.image, report_dir / "sample_image.png");
      break;
    }
}

struct ImageTrial {
  json trial;   ///< trial 0, with what the observers saw and measured
  json timing;  ///< run.image_trial
  std::optional<NoiseLevels> matched;  ///< the base noise, when matched to the observers
};

/// Trial 0: rendered images, the observers, and every method on what they measured.
ImageTrial run_image_trial(const PluginLoader& loader, const Campaign& c, const ExperimentOptions& options,
                           int threads, std::vector<std::string>& warnings) {
  const SessionSpec& spec = c.config->session;
  std::ostream* log = options.log;
  const auto t0 = Clock::now();
  const fs::path work = options.report_dir / (options.keep_images ? "trial0" : ".trial0-tmp");
  fs::remove_all(work);
  const int image_threads = c.config->image_threads > 0 ? c.config->image_threads : threads;
  if (log)
    *log << fmt::format("trial 0: rendering {} images ({} threads)\n", c.joints.size(), image_threads)
         << std::flush;
  render_images(spec, c.joints, work / "images", image_threads);
  const double render_s = seconds_since(t0);
  ObserveOptions oo;
  oo.overlay_dir = work / "overlay";
  oo.threads = image_threads;
  if (log) *log << fmt::format("trial 0: rendered in {:.1f} s; observing\n", render_s) << std::flush;
  const auto t1 = Clock::now();
  // The sets of one method only (the locked sets) are observed apart, after the others,
  // and the matched noise is measured on the others: what the other methods get does not
  // depend on them (the camera pose the legs observer uses is located from the boards).
  const auto own_set = [&](const Sample& s) {
    for (int a = 0; a < c.model->num_actuators(); ++a)
      if (s.set == locked_set_name(a + 1)) return true;
    return false;
  };
  std::vector<Sample> common, own;
  for (const Sample& s : c.joints) (own_set(s) ? own : common).push_back(s);
  ObserveSummary summary = observe_images(loader, *c.model, spec.nominal.values(), spec.camera,
                                          spec.board, work / "images", common, oo);
  const std::vector<Sample> truth = true_observations(spec, c.joints, NoiseLevels{});
  std::vector<Sample> common_truth;
  for (const Sample& s : truth)
    if (!own_set(s)) common_truth.push_back(s);
  const MeasuredNoise measured = measure_noise(common, common_truth);
  if (!own.empty()) {
    const ObserveSummary more = observe_images(loader, *c.model, spec.nominal.values(),
                                               spec.camera, spec.board, work / "images", own, oo);
    summary.images += more.images;
    summary.boards += more.boards;
    summary.rods += more.rods;
    summary.missing.insert(summary.missing.end(), more.missing.begin(), more.missing.end());
  }
  const double observe_s = seconds_since(t1);
  std::vector<Sample> observed;
  for (std::size_t k = 0, i = 0, j = 0; k < c.joints.size(); ++k)
    observed.push_back(own_set(c.joints[k]) ? own[j++] : common[i++]);
  ImageTrial out;
  if (c.config->noise_matched) out.matched = matched_noise(measured, warnings);
  if (options.keep_images) write_session_dataset(spec, observed, truth, work, true);
  copy_sample_image(observed, work, options.report_dir);
  const auto t2 = Clock::now();
  json& t = out.trial;
  t = run_trial(c, 0, -1, 1.0, observed, "images", true);
  t["observed"] = {{"images", summary.images},
                   {"boards", summary.boards},
                   {"rods", summary.rods},
                   {"missing", summary.missing}};
  t["measured_noise"] = noise_json(measured.levels);
  t["measured_noise_rms"] = noise_json(measured.rms);
  t["measured_outliers"] = {{"boards", measured.board_outliers}, {"rods", measured.rod_outliers}};
  t["measured_noise_counts"] = {{"boards", measured.boards},
                                {"rods", measured.rods},
                                {"boards_missing", measured.boards_missing},
                                {"rods_missing", measured.rods_missing}};
  t["board_position_bias"] = vec3(measured.board_position_bias);
  if (!options.keep_images) fs::remove_all(work);
  out.timing = {{"render_seconds", render_s},
                {"observe_seconds", observe_s},
                {"calibrate_seconds", seconds_since(t2)},
                {"images", c.joints.size()}};
  if (log)
    *log << fmt::format(
        "trial 0: {} images rendered in {:.1f} s, observed in {:.1f} s ({} boards, {} rod lines)\n",
        c.joints.size(), render_s, observe_s, summary.boards, summary.rods);
  return out;
}

/// The Cramer-Rao bounds (each method's covariance at the truth, on exact
/// observations, at noise scale 1), the combinations and the two geometries.
void add_truth_figures(const Campaign& c, const NoiseLevels& base, json& results) {
  const SessionSpec& spec = c.config->session;
  json crb;
  {
    std::map<std::string, Identification> at_truth = identify_at_truth(c, base, &crb);
    for (auto& [m, id] : at_truth) crb[m] = vec(c.sds(id));
    json singular;
    for (auto& [m, id] : at_truth) singular[m] = vec(id.identifiability.singular_values);
    results["singular_values_at_truth"] = singular;
  }
  results["crb"] = crb;
  json combos = json::array();
  const Eigen::VectorXd t = c.values(spec.truth), n = c.values(spec.nominal);
  for (std::size_t k = 0; k < c.combinations.size(); ++k)
    combos.push_back({{"text", c.combinations[k].text()},
                      {"true", t[static_cast<Eigen::Index>(k)]},
                      {"nominal", n[static_cast<Eigen::Index>(k)]}});
  results["combinations"] = combos;
  json truth_json, nominal_json;
  for (std::size_t i = 0; i < c.names.size(); ++i) {
    truth_json[c.names[i]] = spec.truth.values()[static_cast<Eigen::Index>(i)];
    nominal_json[c.names[i]] = spec.nominal.values()[static_cast<Eigen::Index>(i)];
  }
  results["truth"] = truth_json;
  results["nominal"] = nominal_json;
}

/// The Monte Carlo trials of this shard, direct path: index 1 + level * trials + r.
std::vector<json> run_monte_carlo(const Campaign& c, const ExperimentOptions& options,
                                  const NoiseLevels& base, int threads, const TrialStore& store) {
  const ExperimentConfig& config = *c.config;
  const SessionSpec& spec = config.session;
  std::vector<int> mine;
  const int total = static_cast<int>(config.noise_scales.size()) * config.trials;
  for (int i = 1; i <= total; ++i)
    if (i % options.shards == options.shard - 1) mine.push_back(i);
  std::vector<json> trials(mine.size());
  const int detail_index = 1;  // the first direct trial keeps its details (when there is no image trial)
  internal::Progress progress(options.log, options.progress_bar, static_cast<int>(mine.size()));
  if (options.log)
    *options.log << fmt::format("{} Monte Carlo trials (shard {}/{}) on {} threads\n", mine.size(),
                                options.shard, options.shards, threads)
                 << std::flush;
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex mutex;
  const auto work = [&] {
    for (std::size_t k = next++; k < mine.size(); k = next++) {
      try {
        throw_if_interrupted();
        const int i = mine[k];
        const std::string name = fmt::format("trial-{:06d}", i);
        if (auto done = store.load(name)) {
          trials[k] = std::move(*done);
        } else {
          const int level = (i - 1) / std::max(1, config.trials);
          const double scale = config.noise_scales[static_cast<std::size_t>(level)];
          const std::vector<Sample> samples = direct_observations(
              spec, c.joints, internal::scaled(base, scale, config.noise_scaled),
              internal::trial_seed(spec.seed, static_cast<std::uint64_t>(i)));
          trials[k] = run_trial(c, i, level, scale, samples, "direct", !spec.images && i == detail_index);
          throw_if_interrupted();  // a trial cut short by the signal is not kept
          store.save(name, trials[k]);
        }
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
  return trials;
}

/// Trial 0 through the images, or as an interrupted run of the campaign left it.
ImageTrial image_trial(const PluginLoader& loader, const Campaign& c, const ExperimentOptions& options,
                       int threads, std::vector<std::string>& warnings, const TrialStore& store) {
  ImageTrial out;
  if (auto done = store.load("trial-000000")) {
    out.trial = std::move((*done)["trial"]);
    out.timing = std::move((*done)["timing"]);
    if (const json& m = (*done)["matched"]; !m.is_null())
      out.matched = NoiseLevels{m["board_position"].get<double>(), m["board_angle"].get<double>(),
                                m["leg_direction"].get<double>(), m["leg_moment"].get<double>()};
    for (const auto& w : (*done)["warnings"]) warnings.push_back(w.get<std::string>());
    return out;
  }
  out = run_image_trial(loader, c, options, threads, warnings);
  throw_if_interrupted();
  store.save("trial-000000", {{"trial", out.trial},
                              {"timing", out.timing},
                              {"matched", out.matched ? noise_json(*out.matched) : json()},
                              {"warnings", warnings}});
  return out;
}

/// The phases after the set-up, written into options.report_dir (the staging folder).
void run_phases(const PluginLoader& loader, Campaign& c, const ExperimentOptions& options,
                int threads, json& results, json& run, const TrialStore& store) {
  const SessionSpec& spec = c.config->session;
  std::ostream* log = options.log;
  c.combinations = campaign_combinations(c);

  // Base noise: trial 0 through the images and the observers, or the configured levels.
  NoiseLevels base = spec.noise;
  json trial0;
  std::vector<std::string> warnings;
  if (spec.images) {
    ImageTrial image = image_trial(loader, c, options, threads, warnings, store);
    if (image.matched) base = *image.matched;
    trial0 = std::move(image.trial);
    run["image_trial"] = std::move(image.timing);
  }
  for (const auto& w : warnings)
    if (log) *log << "warning: " << w << '\n';
  results["warnings"] = warnings;
  results["base_noise"] = noise_json(base);
  results["noise_source"] =
      spec.images && c.config->noise_matched ? "matched to the observers of trial 0" : "configured";
  add_truth_figures(c, base, results);

  std::vector<json> trials = run_monte_carlo(c, options, base, threads, store);
  json all = json::array();
  if (spec.images && options.shard == 1) all.push_back(trial0);
  for (auto& t : trials) all.push_back(std::move(t));
  results["trials"] = all;
  results["shard"] = {{"index", options.shard}, {"count", options.shards}};
  if (store.loaded() > 0) run["resumed_trials"] = store.loaded();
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
  c.names = internal::parameter_names(spec.nominal);
  for (const std::string& m : config.methods) {
    c.methods[m] = load_method(loader, m);
    c.methods[m]->check_supports(*c.model);
  }
  c.joints = session_joints(spec);
  // The report is written into REPORT_DIR's staging folder and replaces a previous
  // report whole at the end (no stale plots); finished trials are kept there for --resume.
  OutputTransaction tx(options.report_dir, {.what = "experiment report",
                                            .marker = "results.json",
                                            .keep_partial = options.resume});
  ExperimentOptions staged = options;
  staged.report_dir = tx.staging();

  json results;
  results["pmcal_version"] = PMCAL_VERSION;
  results["opencv_version"] = CV_VERSION;
  results["ceres_version"] = CERES_VERSION_STRING;
  results["config"] = config_json(config, static_cast<int>(c.joints.size()));
  const json identity = {{"config", results["config"]},
                         {"pmcal_version", PMCAL_VERSION},
                         {"shard", {options.shard, options.shards}}};
  std::optional<TrialStore> opened;
  try {
    opened.emplace(tx.staging() / ".resume", identity, options.resume, log);
  } catch (const InputError&) {
    tx.keep();  // another campaign's partial run: not ours to delete
    throw;
  }
  const TrialStore& store = *opened;
  json run;
  run["threads"] = threads;
  try {
    run_phases(loader, c, staged, threads, results, run, store);
    run["wall_seconds"] = seconds_since(t_start);
    results["run"] = run;
    const std::string text = internal::write_report(results, tx.staging(), log);
    store.remove();  // last: a signal during the report keeps the trials for --resume
    tx.commit();
    return text;
  } catch (const Interrupted&) {
    tx.keep();
    if (log && fs::is_directory(store.dir()))
      *log << fmt::format("{} finished trial(s) kept in '{}'; the same command with --resume "
                          "continues the campaign\n",
                          std::distance(fs::directory_iterator(store.dir()), fs::directory_iterator()) - 1,
                          tx.staging().string());
    throw;
  }
}

}  // namespace pmcal
