// pmcal: kinematic calibration of parallel mechanisms by vision.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"

#ifndef PMCAL_VERSION
#define PMCAL_VERSION "unknown"
#endif

namespace {
/// The first argument that is neither an option nor --plugin-dir's value: what the
/// user meant as the subcommand.
std::string first_word(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--plugin-dir") ++i;
    else if (!arg.empty() && arg.front() != '-') return arg;
  }
  return "";
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pmcal: kinematic calibration of parallel mechanisms by vision", "pmcal"};
  app.set_version_flag("--version", PMCAL_VERSION);
  app.require_subcommand(1);
  pmcal::cli::Globals globals;
  app.add_option("--plugin-dir", globals.plugin_dirs,
                 "Folder searched for plugins before the default path (repeatable)")
      ->check(CLI::ExistingDirectory);

  std::map<const CLI::App*, pmcal::cli::Action> actions;
  const auto add = [&](pmcal::cli::Action action) {
    actions[app.get_subcommands({}).back()] = std::move(action);
  };
  add(pmcal::cli::add_plugins_command(app, globals));
  add(pmcal::cli::add_eval_command(app, globals));
  add(pmcal::cli::add_urdf_command(app, globals));
  add(pmcal::cli::add_identifiability_command(app, globals));
  add(pmcal::cli::add_calibrate_command(app, globals));
  add(pmcal::cli::add_camera_command(app, globals));
  add(pmcal::cli::add_render_command(app, globals));
  add(pmcal::cli::add_observe_command(app, globals));
  add(pmcal::cli::add_simulate_command(app, globals));
  add(pmcal::cli::add_experiment_command(app, globals));
  add(pmcal::cli::add_check_command(app, globals));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
    const std::string word = first_word(argc, argv);
    if (e.get_exit_code() != 0 && app.get_subcommands().empty() && !word.empty() &&
        std::find(names.begin(), names.end(), word) == names.end()) {
      std::cerr << fmt::format("pmcal: unknown subcommand '{}' (the subcommands are: {})\n"
                               "Run with --help for more information.\n",
                               word, fmt::join(names, ", "));
      return e.get_exit_code();
    }
    return app.exit(e);
  }
  pmcal::install_interrupt_handlers();
  int status = 0;
  try {
    for (const CLI::App* sub : app.get_subcommands())
      if (auto it = actions.find(sub); it != actions.end()) {
        status = it->second();
        break;
      }
  } catch (const pmcal::Interrupted& e) {
    std::cerr << "pmcal: " << e.what() << "; no output was written or replaced\n";
    return e.exit_status();
  } catch (const pmcal::Error& e) {
    std::cerr << "pmcal: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "pmcal: internal error: " << e.what() << '\n';
    return 3;
  }
  // A signal during the last step (printing) still says the run did not end normally.
  if (const int s = pmcal::interrupt_signal(); s != 0 && status == 0) {
    std::cerr << "pmcal: " << pmcal::Interrupted(s).what() << " (after the output was written)\n";
    return 128 + s;
  }
  return status;
}
