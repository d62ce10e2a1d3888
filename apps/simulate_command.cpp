// pmcal simulate SCENE.yaml -o DATASET: a simulated calibration session written as
// a dataset (docs/dataset.md), with its ground truth in DATASET/truth/.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <iostream>
#include <thread>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/core/yaml.hpp"
#include "pmcal/experiment/session.hpp"

namespace pmcal::cli {

namespace {
struct SimulateOptions {
  std::filesystem::path scene, output;
  int threads = 0;
};
}  // namespace

Action add_simulate_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<SimulateOptions>();
  CLI::App* cmd =
      app.add_subcommand("simulate", "Simulate a calibration session and write it as a dataset");
  cmd->add_option("scene", opt->scene,
                  "Session file: a scene (docs/rendering.md) plus truth, pose_sets, "
                  "measurement, noise, seed (docs/experiments.md)")
      ->required();
  cmd->add_option("-o,--output", opt->output, "Dataset directory to write")->required();
  cmd->add_option("--threads", opt->threads, "Rendering threads (0: all cores)")->check(kThreads);
  return [&globals, opt]() {
    PMCAL_THROW_UNLESS(std::filesystem::is_regular_file(opt->scene), InputError,
                       "no scene file '{}'", opt->scene.string());
    const YAML::Node doc = load_yaml_file(opt->scene, "session file");
    const PluginLoader loader = globals.loader();
    SessionSpec spec = parse_session(loader, doc, opt->scene);
    // A dataset holds the pose sets of every method plugin for its mechanism (the
    // I4's four-step legs method: the locked sets, when pose_sets.locked is not 0).
    for (const auto& method : method_plugins_for(loader, *spec.model))
      for (const std::string& kind : method->pose_sets()) spec.pose_set_kinds.insert(kind);
    check_visibility(spec, opt->scene);
    const std::vector<Sample> joints = session_joints(spec);
    const std::vector<Sample> truth = true_observations(spec, joints, spec.noise);
    const int threads = opt->threads > 0
                            ? opt->threads
                            : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    // The dataset is written whole into a staging folder, then put in place.
    OutputTransaction tx(opt->output, {.what = "dataset", .marker = "dataset.yaml"});
    const std::filesystem::path& dir = tx.staging();
    if (spec.images) {
      render_images(spec, joints, dir / "images", threads);
      write_session_dataset(spec, joints, truth, dir, true);
      tx.commit();
      std::cout << fmt::format(
          "{}: {} images rendered to {}; run `pmcal observe {}` for the observations\n",
          spec.model->name(), joints.size(), (opt->output / "images").string(),
          opt->output.string());
    } else {
      const std::vector<Sample> samples =
          direct_observations(spec, joints, spec.noise, spec.seed ^ 0x6e6f697365ull);
      write_session_dataset(spec, samples, truth, dir, false);
      tx.commit();
      std::cout << fmt::format("{}: {} samples with direct observations written to {}\n",
                               spec.model->name(), samples.size(), opt->output.string());
    }
    return 0;
  };
}

}  // namespace pmcal::cli
