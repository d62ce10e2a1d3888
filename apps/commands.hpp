// Subcommands of the `pmcal` command line. Each registers itself on the CLI11 app
// and runs when selected; errors are pmcal::Error, reported by main().
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pmcal/loader/loader.hpp"

namespace pmcal::cli {

/// Options every subcommand shares.
struct Globals {
  std::vector<std::filesystem::path> plugin_dirs;  ///< --plugin-dir, searched first
  PluginLoader loader() const { return PluginLoader(plugin_dirs); }
};

/// Adds a subcommand; returns the action that runs it once parsing succeeded.
using Action = std::function<int()>;
Action add_plugins_command(CLI::App& app, const Globals& globals);
Action add_eval_command(CLI::App& app, const Globals& globals);
Action add_urdf_command(CLI::App& app, const Globals& globals);
Action add_identifiability_command(CLI::App& app, const Globals& globals);
Action add_calibrate_command(CLI::App& app, const Globals& globals);
Action add_camera_command(CLI::App& app, const Globals& globals);
Action add_render_command(CLI::App& app, const Globals& globals);
Action add_observe_command(CLI::App& app, const Globals& globals);
Action add_simulate_command(CLI::App& app, const Globals& globals);
Action add_experiment_command(CLI::App& app, const Globals& globals);
Action add_check_command(CLI::App& app, const Globals& globals);

/// The mechanism's nominal geometry, or the YAML file's when `file` is not empty.
ParameterSet load_geometry(const MechanismModel& model, const std::filesystem::path& file);

}  // namespace pmcal::cli
