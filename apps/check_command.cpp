// `pmcal check MECH`: checks a mechanism plugin's kernel (pmcal/core/testing/check_mechanism.hpp).
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "pmcal/core/testing/check_mechanism.hpp"

namespace pmcal::cli {

namespace {

struct CheckCommandOptions {
  std::string mechanism;
  std::filesystem::path geometry;
  testing::CheckOptions check;
  bool json = false;
};

nlohmann::json to_json(const testing::MechanismCheckReport& report) {
  nlohmann::json out;
  out["mechanism"] = report.mechanism;
  out["poses"] = report.poses.size();
  out["passed"] = report.passed();
  out["checks"] = nlohmann::json::array();
  for (const testing::CheckResult& r : report.checks)
    out["checks"].push_back({{"name", r.name},
                             {"applicable", r.applicable},
                             {"passed", r.passed()},
                             {"poses", r.poses},
                             {"compared", r.compared},
                             {"worst_error", r.worst_error},
                             {"worst_tolerance", r.worst_tolerance},
                             {"failure_count", r.failure_count},
                             {"failures", r.failures},
                             {"note", r.note}});
  return out;
}

}  // namespace

Action add_check_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<CheckCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "check",
      "Check a mechanism's kernel on random workspace poses: its Jacobian against the "
      "IKM's automatic derivative, round trips, derivatives against central differences, "
      "rods against the IKM. Exit 0 when every check passes, 2 when one fails");
  cmd->add_option("mechanism", opt->mechanism, "Mechanism plugin name (see `pmcal plugins`)")
      ->required();
  cmd->add_option("--geometry", opt->geometry, "Geometry YAML (default: the nominal geometry)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--poses", opt->check.poses, "Random workspace poses")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--seed", opt->check.seed, "Seed of the poses")
      ->check(kSeed)
      ->capture_default_str();
  cmd->add_flag("--json", opt->json, "Print the report as JSON");
  return [&globals, opt]() {
    const auto model = globals.loader().load_mechanism(opt->mechanism);
    const ParameterSet geometry = load_geometry(*model, opt->geometry);
    const testing::MechanismCheckReport report =
        testing::check_mechanism(*model, geometry.values(), opt->check);
    if (opt->json) {
      std::cout << to_json(report).dump(2) << '\n';
    } else {
      std::cout << fmt::format("pmcal check {}: {} poses, seed {}\n", report.mechanism,
                               report.poses.size(), opt->check.seed)
                << report.summary();
      for (const testing::CheckResult& r : report.checks) {
        for (const std::string& f : r.failures) std::cout << "  " << f << '\n';
        if (r.failure_count > static_cast<int>(r.failures.size()))
          std::cout << fmt::format("  {}: ... and {} more failures\n", r.name,
                                   r.failure_count - static_cast<int>(r.failures.size()));
      }
    }
    if (report.passed()) return 0;
    std::vector<std::string> failed;
    for (const testing::CheckResult& r : report.checks)
      if (!r.passed()) failed.push_back(r.name);
    std::cerr << fmt::format("pmcal: check: '{}' fails {} of {} checks: {}\n", report.mechanism,
                             failed.size(), report.checks.size(), fmt::join(failed, "; "));
    return 2;
  };
}

}  // namespace pmcal::cli
