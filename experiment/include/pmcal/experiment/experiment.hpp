// Comparative calibration campaigns (`pmcal experiment`): one simulated session,
// several methods, Monte Carlo trials over measurement noise, and a report.
// Trial 0 goes through rendered images and the real observers when the
// measurement is `images`; the other trials use direct noisy observations with
// the noise the observers achieved in trial 0. Trials are seeded from the
// campaign seed and their index only, so results do not depend on threads or shards.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "pmcal/identification/identifiability.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/experiment/session.hpp"

namespace pmcal {

struct ExperimentConfig {
  std::filesystem::path file;  ///< empty for the built-in default
  std::string text;            ///< the configuration's YAML, kept in results.json
  SessionSpec session;
  /// Methods (load_method, method.hpp): method plugins, identifier plugins or mixtures
  /// a+b, `joint`. Without a `methods` field: these, with every method plugin that
  /// supports the mechanism after the first.
  std::vector<std::string> methods = {"ikm", "legs", "jacobian", "joint"};
  std::string proposed = "jacobian";         ///< the method the ranking compares with the others
  int trials = 40;                           ///< Monte Carlo trials per noise level
  std::vector<double> noise_scales = {1.0};  ///< noise levels, as factors of the base noise
  std::string noise_scaled = "all";          ///< what the factors scale: all, legs or boards
  bool noise_matched = true;  ///< images: base noise = what the observers achieved in trial 0
  int image_threads = 0;      ///< observers' and renderer's threads (0: the campaign's)
  /// Scale each method's standard deviations by sqrt(its variance factor) (field
  /// `scale_sd`, default false: the covariance of the stated noise model).
  bool scale_sd = false;
  /// From the report.yaml of the mechanism's package, read when the configuration is
  /// (by the same loader): the combinations compared (empty: the identifiable ones) and
  /// published figures printed beside Tables II and III ("table_ii", "table_iii").
  std::vector<Combination> package_combinations;
  std::map<std::string, std::string> published;
};

/// The default experiment: the installed share/pmcal/experiments/default.yaml (a copy of
/// the I4 package's experiment.yaml, docs/experiments.md); `file` stays empty.
ExperimentConfig default_experiment(const PluginLoader& loader);
/// Reads a configuration: the session's fields (parse_session) and methods,
/// proposed, trials, noise_scales. Every error names the file, line and field,
/// including unknown methods (whose plugins are loaded here).
ExperimentConfig read_experiment_config(const PluginLoader& loader,
                                        const std::filesystem::path& file);
/// share/pmcal/experiments/default.yaml, of the build tree or the install (pmcal_data_file).
std::filesystem::path default_experiment_file();
/// The default configuration's YAML text (what default_experiment() parses); InputError
/// naming the places looked in if the data file is not installed.
const std::string& default_experiment_text();

struct ExperimentOptions {
  std::filesystem::path report_dir = "experiment-report";
  std::optional<int> trials;          ///< overrides the configuration's
  std::optional<std::uint64_t> seed;  ///< overrides the configuration's
  int threads = 0;                    ///< 0: all cores
  int shard = 1, shards = 1;          ///< run trials i with i % shards == shard - 1
  bool keep_images = false;           ///< keep trial 0's dataset in REPORT_DIR/trial0
  /// Reuse the trials an interrupted run of the same campaign kept in REPORT_DIR's
  /// partial folder (.REPORT_DIR.partial); without it, that folder is cleared.
  bool resume = false;
  bool progress_bar = false;          ///< redraw a bar (a TTY), else sparse lines
  std::ostream* log = nullptr;        ///< progress and timings (stderr)
};

/// Runs the campaign, writes REPORT_DIR (results.json, CSV tables, report.md and,
/// when python3 and matplotlib are there, PNG plots) and returns the printed tables.
/// The report replaces a previous one whole (OutputTransaction); a signal throws
/// Interrupted and keeps the finished trials for options.resume.
std::string run_experiment(const PluginLoader& loader, const ExperimentConfig& config,
                           const ExperimentOptions& options);

/// Merges the results.json of shard runs of one campaign into `out` (the report
/// of the whole campaign, as an unsharded run would write it) and returns the tables.
std::string merge_experiments(const std::vector<std::filesystem::path>& shard_dirs,
                              const std::filesystem::path& out, std::ostream* log = nullptr);

/// The combinations a campaign compares: config.package_combinations if the package
/// names any; otherwise those `report` identifies.
std::vector<Combination> compared_combinations(const ExperimentConfig& config,
                                               const IdentifiabilityReport* report);

}  // namespace pmcal
