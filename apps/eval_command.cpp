#include <iostream>

#include <fmt/format.h>

#include "commands.hpp"
#include "pmcal/core/csv.hpp"
#include "pmcal/core/error.hpp"

namespace pmcal::cli {

ParameterSet load_geometry(const MechanismModel& model, const std::filesystem::path& file) {
  ParameterSet geometry = model.nominal();
  if (!file.empty()) geometry.load_yaml(file);
  return geometry;
}

namespace {

struct EvalOptions {
  std::string mechanism;
  std::string function;
  std::filesystem::path geometry;
  std::filesystem::path input;
};

std::vector<std::string> joint_names(int n) {
  std::vector<std::string> names;
  for (int i = 1; i <= n; ++i) names.push_back(fmt::format("q{}", i));
  return names;
}

/// Evaluates every row into one buffer, so that an error leaves stdout empty.
std::string evaluate(const MechanismModel& model, const ParameterSet& geometry,
                     const std::string& function, const CsvTable& table) {
  const int n = model.num_actuators(), m = model.pose_dim();
  const bool from_joints = function == "dkm";
  const std::vector<std::string> inputs = from_joints ? joint_names(n) : model.pose_names();
  const std::vector<std::size_t> columns = table.columns(inputs);

  std::string out;
  if (function == "ikm") out = csv_line(joint_names(n));
  if (function == "dkm") out = csv_line(model.pose_names());
  if (function == "jacobian") {
    std::vector<std::string> names;
    for (int i = 1; i <= n; ++i)
      for (int j = 1; j <= m; ++j) names.push_back(fmt::format("J{}{}", i, j));
    out = csv_line(names);
  }
  for (std::size_t row = 0; row < table.rows(); ++row) {
    const Eigen::VectorXd input = table.numbers(row, columns);
    try {
      if (function == "ikm") {
        out += csv_line(ikm_within_strokes(model, geometry, input));
      } else if (function == "dkm") {
        check_strokes(model, geometry.strokes(), input);
        out += csv_line(model.dkm(geometry.values(), input));
      } else {
        const Eigen::MatrixXd J = model.jacobian(geometry.values(), input);
        const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Jr = J;
        out += csv_line(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(Jr.data(), J.size())));
      }
    } catch (const WorkspaceError& e) {
      throw WorkspaceError(fmt::format("{}: {}", table.where(row), e.what()));
    } catch (const NumericalError& e) {
      throw NumericalError(fmt::format("{}: {}", table.where(row), e.what()));
    }
  }
  return out;
}

}  // namespace

Action add_eval_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Evaluate a mechanism model on every row of a CSV file and print CSV");
  cmd->add_option("mechanism", opt->mechanism, "Mechanism plugin name (see `pmcal plugins`)")
      ->required();
  cmd->add_option("function", opt->function,
                  "ikm (pose columns -> q1..qn), dkm (q1..qn -> pose), jacobian (pose -> "
                  "J11..Jnm, dq/dX row-major)")
      ->required()
      ->check(CLI::IsMember({"ikm", "dkm", "jacobian"}));
  cmd->add_option("--geometry", opt->geometry, "Geometry YAML (default: the nominal geometry)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--input", opt->input, "CSV file with a header")
      ->required()
      ->check(CLI::ExistingFile);
  return [&globals, opt]() {
    const auto model = globals.loader().load_mechanism(opt->mechanism);
    const ParameterSet geometry = load_geometry(*model, opt->geometry);
    const CsvTable table = CsvTable::read(opt->input);
    std::cout << evaluate(*model, geometry, opt->function, table);
    return 0;
  };
}

}  // namespace pmcal::cli
