#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"

namespace pmcal::cli {

Action add_plugins_command(CLI::App& app, const Globals& globals) {
  CLI::App* cmd = app.add_subcommand("plugins", "List every plugin found on the search path");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print JSON instead of a table");
  return [&globals, json]() {
    const PluginLoader loader = globals.loader();
    std::vector<std::string> problems;
    const std::vector<PluginRecord> records = loader.list(&problems);
    if (*json) {
      nlohmann::json out;
      out["plugins"] = nlohmann::json::array();
      for (const auto& r : records)
        out["plugins"].push_back({{"kind", to_string(r.kind)}, {"name", r.name},
                                  {"version", r.version}, {"description", r.description},
                                  {"path", r.path.string()}});
      out["search_path"] = nlohmann::json::array();
      for (const auto& dir : loader.search_path()) out["search_path"].push_back(dir.string());
      out["problems"] = problems;
      std::cout << out.dump(2) << '\n';
    } else {
      std::cout << fmt::format("{:<11} {:<12} {:<8} {}\n", "KIND", "NAME", "VERSION", "PATH");
      for (const auto& r : records)
        std::cout << fmt::format("{:<11} {:<12} {:<8} {}\n", to_string(r.kind), r.name, r.version,
                                 r.path.string());
      for (const auto& problem : problems) std::cerr << "pmcal: warning: " << problem << '\n';
    }
    return 0;
  };
}

}  // namespace pmcal::cli
