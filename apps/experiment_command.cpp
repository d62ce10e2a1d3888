// pmcal experiment [CONFIG.yaml | --mechanism NAME] [-o REPORT_DIR]: a comparative
// calibration campaign (docs/experiments.md); --mechanism runs the experiment.yaml of a
// mechanism's package; with neither, the installed default (share/pmcal/experiments).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/experiment/experiment.hpp"

namespace pmcal::cli {

namespace {
struct ExperimentCliOptions {
  std::filesystem::path config;
  std::string mechanism;
  std::filesystem::path output = "experiment-report";
  std::vector<std::filesystem::path> merge;
  int trials = -1, threads = 0;
  long long seed = -1;
  std::string shard;
  bool keep_images = false, print_default = false, resume = false;
};

std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  try {
    PMCAL_THROW_UNLESS(slash != std::string::npos, InputError, "");
    std::size_t a = 0, b = 0;
    const int k = std::stoi(s.substr(0, slash), &a), n = std::stoi(s.substr(slash + 1), &b);
    PMCAL_THROW_UNLESS(a == slash && b == s.size() - slash - 1 && n >= 1 && k >= 1 && k <= n,
                       InputError, "");
    return {k, n};
  } catch (const std::exception&) {
    throw InputError(fmt::format("--shard '{}': expected K/N with 1 <= K <= N, e.g. 2/4", s));
  }
}
}  // namespace

Action add_experiment_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<ExperimentCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "experiment", "Run a comparative calibration campaign (default: the installed default experiment)");
  cmd->add_option("config", opt->config,
                  "Experiment configuration (docs/experiments.md); none: the installed default");
  cmd->add_option("--mechanism", opt->mechanism,
                  "Run the default experiment of this mechanism's package (its experiment.yaml)");
  cmd->add_option("-o,--output", opt->output,
                  "Report folder (results.json, CSV tables, report.md, plots)");
  cmd->add_option("--trials", opt->trials,
                  "Monte Carlo trials per noise level (overrides the configuration)")
      ->check(CLI::Range(1, kMaxTrials));
  cmd->add_option("--threads", opt->threads, "Threads (0: all cores)")->check(kThreads);
  cmd->add_option("--seed", opt->seed, "Campaign seed (overrides the configuration)")
      ->check(kSeed);
  cmd->add_option("--shard", opt->shard, "Run shard K of N (K/N): trials i with i mod N = K - 1");
  cmd->add_option("--merge", opt->merge, "Merge the reports of shard runs (folders) into -o")
      ->expected(1, -1);
  cmd->add_flag("--keep-images", opt->keep_images,
                "Keep trial 0's images and dataset in REPORT_DIR/trial0");
  cmd->add_flag("--resume", opt->resume,
                "Continue an interrupted run to the same -o: its finished trials are not redone");
  cmd->add_flag("--print-default", opt->print_default,
                "Print the default configuration (of --mechanism, if given) and exit");
  return [&globals, opt]() {
    const bool tty = ::isatty(::fileno(stderr)) != 0;
    PMCAL_THROW_UNLESS(!opt->print_default || opt->config.empty(), InputError,
                       "--print-default prints a default configuration: give no CONFIG with it "
                       "(--mechanism NAME prints that mechanism's)");
    if (!opt->mechanism.empty()) {
      PMCAL_THROW_UNLESS(opt->config.empty() && opt->merge.empty(), InputError,
                         "--mechanism {} runs that mechanism's experiment: give no CONFIG and no "
                         "--merge with it",
                         opt->mechanism);
      const PluginLoader loader = globals.loader();
      const auto file = mechanism_data_file(loader, opt->mechanism, "experiment.yaml");
      PMCAL_THROW_UNLESS(file.has_value(), InputError, "--mechanism: {}",
                         missing_mechanism_file(loader, opt->mechanism, "experiment.yaml"));
      opt->config = *file;
    }
    if (opt->print_default) {
      std::cout << (opt->config.empty() ? default_experiment_text() : read_text_file(opt->config));
      return 0;
    }
    if (!opt->merge.empty()) {
      PMCAL_THROW_UNLESS(opt->config.empty() && opt->shard.empty(), InputError,
                         "--merge takes shard folders only (no CONFIG, no --shard)");
      std::cout << merge_experiments(opt->merge, opt->output, &std::cerr);
      std::cout << fmt::format("wrote {}\n", (opt->output / "report.md").string());
      return 0;
    }
    const PluginLoader loader = globals.loader();
    ExperimentOptions options;
    options.report_dir = opt->output;
    if (opt->trials >= 0) options.trials = opt->trials;
    if (opt->seed >= 0) options.seed = static_cast<std::uint64_t>(opt->seed);
    options.threads = opt->threads;
    if (!opt->shard.empty()) std::tie(options.shard, options.shards) = parse_shard(opt->shard);
    options.keep_images = opt->keep_images;
    options.resume = opt->resume;
    options.progress_bar = tty;
    options.log = &std::cerr;
    PMCAL_THROW_UNLESS(opt->config.empty() || std::filesystem::is_regular_file(opt->config),
                       InputError, "no experiment configuration '{}'", opt->config.string());
    const ExperimentConfig config = opt->config.empty()
                                        ? default_experiment(loader)
                                        : read_experiment_config(loader, opt->config);
    std::cout << run_experiment(loader, config, options);
    std::cout << fmt::format("wrote {}\n", (opt->output / "report.md").string());
    return 0;
  };
}

}  // namespace pmcal::cli
