// pmcal: kinematic calibration of parallel mechanisms by vision.
#include <cstdio>
#include <iostream>
#include <map>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"

#ifndef PMCAL_VERSION
#define PMCAL_VERSION "unknown"
#endif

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
