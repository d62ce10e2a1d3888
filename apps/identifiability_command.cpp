#include <iostream>
#include <random>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pmcal/csv.hpp"
#include "pmcal/error.hpp"
#include "pmcal/identify.hpp"
#include "pmcal/jacobian_method.hpp"
#include "pmcal/simulate.hpp"

namespace pmcal::cli {

namespace {

struct IdentifiabilityOptions {
  std::string mechanism, method = "jacobian";
  std::filesystem::path poses, geometry;
  double sigma_direction = 1e-3;
  bool json = false;
};

/// Whitened residual blocks of `method` for noise-free observations at `joints`.
std::vector<ResidualBlock> blocks_for(const MechanismModel& model, const ParameterSet& geometry,
                                      const std::vector<Eigen::VectorXd>& joints,
                                      const IdentifiabilityOptions& opt) {
  NoiseLevels noise;
  noise.leg_direction = opt.sigma_direction;
  std::vector<Sample> samples;
  for (const auto& q : joints) samples.push_back(observe(model, geometry.values(), Setup{}, q, "identification", noise));
  std::vector<const Sample*> pointers;
  for (const auto& s : samples) pointers.push_back(&s);
  const std::vector<MeasuredJacobian> storage = measure_jacobians(model, geometry.values(), BaseAxes{}, pointers);
  return jacobian_blocks(model, storage);
}

IdentifiabilityReport report_for(const MechanismModel& model, const ParameterSet& geometry,
                                 const std::vector<Eigen::VectorXd>& joints,
                                 const IdentifiabilityOptions& opt) {
  const auto blocks = blocks_for(model, geometry, joints, opt);
  std::vector<std::string> names;
  for (std::size_t i : geometry.free_indices()) names.push_back(geometry.info()[i].name);
  return analyse_blocks(blocks, geometry, static_cast<int>(joints.size()));
}

nlohmann::json texts(const std::vector<Combination>& combinations) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : combinations) out.push_back(c.text());
  return out;
}

}  // namespace

Action add_identifiability_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<IdentifiabilityOptions>();
  CLI::App* cmd = app.add_subcommand(
      "identifiability",
      "Which parameter combinations a method identifies from a pose set, at a geometry");
  cmd->add_option("mechanism", opt->mechanism, "Mechanism plugin name")->required();
  cmd->add_option("--method", opt->method, "Identification method")
      ->check(CLI::IsMember({"jacobian"}));
  cmd->add_option("--poses", opt->poses, "CSV of poses, as for `pmcal eval ... ikm`")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--geometry", opt->geometry, "Geometry YAML (default: nominal)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--sigma-direction", opt->sigma_direction,
                  "Leg direction noise (rad) that whitens the residuals")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", opt->json, "Print JSON");
  return [&globals, opt]() {
    const auto model = globals.loader().load_mechanism(opt->mechanism);
    const ParameterSet geometry = load_geometry(*model, opt->geometry);
    const CsvTable table = CsvTable::read(opt->poses);
    const auto columns = table.columns(model->pose_names());
    std::vector<Eigen::VectorXd> joints;
    for (std::size_t row = 0; row < table.rows(); ++row) {
      try {
        joints.push_back(model->ikm(geometry.values(), table.numbers(row, columns)));
      } catch (const WorkspaceError& e) {
        throw WorkspaceError(fmt::format("{}: {}", table.where(row), e.what()));
      }
    }
    PMCAL_THROW_UNLESS(!joints.empty(), InputError, "{}: no poses", table.source());
    const IdentifiabilityReport report = report_for(*model, geometry, joints, *opt);
    // What a rich pose set identifies, to name what this one loses.
    std::mt19937_64 rng(1);
    const IdentifiabilityReport reference = report_for(
        *model, geometry,
        [&] {
          std::vector<Eigen::VectorXd> q;
          for (const auto& X : sample_workspace(*model, geometry.values(), 100, rng))
            q.push_back(model->ikm(geometry.values(), X));
          return q;
        }(),
        *opt);
    const std::vector<Combination> lost = lost_combinations(reference, report);

    if (opt->json) {
      nlohmann::json out;
      out["mechanism"] = model->name();
      out["method"] = opt->method;
      out["poses"] = joints.size();
      out["parameters"] = report.parameters;
      out["rank"] = report.rank;
      out["singular_values"] = std::vector<double>(report.singular_values.data(),
                                                   report.singular_values.data() + report.singular_values.size());
      out["identifiable"] = texts(report.identifiable);
      out["unidentifiable"] = texts(report.unidentifiable);
      out["lost"] = texts(lost);
      out["observability"] = {{"O1", report.indices.O1}, {"O2", report.indices.O2},
                              {"O3", report.indices.O3}, {"O4", report.indices.O4}};
      std::cout << out.dump(2) << '\n';
      return 0;
    }
    std::cout << fmt::format("{} with the {} method over {} poses: rank {} of {} free parameters\n",
                             model->name(), opt->method, joints.size(), report.rank,
                             report.parameters.size());
    std::cout << "identifiable combinations (base parameter first):\n";
    for (const auto& c : report.identifiable) std::cout << "  " << c.text() << '\n';
    std::cout << "directions no measurement sees:\n";
    for (const auto& c : report.unidentifiable) std::cout << "  " << c.text() << '\n';
    std::cout << fmt::format("singular values: {:.4g}\n", fmt::join(report.singular_values, ", "));
    std::cout << fmt::format("observability: O1 {:.4g}  O2 {:.4g}  O3 {:.4g}  O4 {:.4g}\n",
                             report.indices.O1, report.indices.O2, report.indices.O3, report.indices.O4);
    if (!lost.empty()) {
      std::cout << fmt::format("warning: this pose set loses {} combination(s) that 100 workspace "
                               "poses identify:\n", lost.size());
      for (const auto& c : lost) std::cout << "  " << c.text() << '\n';
    }
    return 0;
  };
}

}  // namespace pmcal::cli
