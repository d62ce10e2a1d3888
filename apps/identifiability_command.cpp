#include <iostream>
#include <random>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "pmcal/core/csv.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/identification/error_term.hpp"
#include "pmcal/identification/jacobian_method.hpp"
#include "pmcal/identification/simulate.hpp"

namespace pmcal::cli {

namespace {

struct IdentifiabilityOptions {
  std::string mechanism, method = "jacobian";
  std::filesystem::path poses, geometry;
  NoiseLevels noise{1e-4, 5e-4, 1e-3, 1e-3};
  double camera_distance = 2.0;
  bool json = false;
};

/// Where the analysis imagines the camera: `distance` in front of the workspace
/// centre along +x_B, looking back at it, image rows along -z_B; the board 5 cm
/// below the end-effector.
Setup default_setup(const MechanismModel& model, const ParameterSet& geometry, double distance) {
  const PoseBox box = model.workspace_box();
  const Eigen::Vector3d centre =
      model.end_effector(geometry.values(), (box.lower + box.upper) / 2).translation();
  Eigen::Matrix3d R_BC;
  R_BC.col(2) = -Eigen::Vector3d::UnitX();
  R_BC.col(1) = -Eigen::Vector3d::UnitZ();
  R_BC.col(0) = R_BC.col(1).cross(R_BC.col(2));
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.linear() = R_BC;
  X_BC.translation() = centre + Eigen::Vector3d(distance, 0, 0);
  Setup setup;
  setup.X_CB = X_BC.inverse();
  setup.X_ET.translation() = Eigen::Vector3d(0, 0, -0.05);
  return setup;
}

/// The identifiability of `terms` for noise-free observations at `joints` (plus,
/// for terms that read them, the base-axes sets about the workspace centre).
IdentifiabilityReport report_for(const MechanismModel& model, const ParameterSet& geometry,
                                 const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                                 const std::vector<Eigen::VectorXd>& joints,
                                 const IdentifiabilityOptions& opt) {
  const Setup setup = default_setup(model, geometry, opt.camera_distance);
  const Eigen::VectorXd xi = geometry.values();
  std::vector<Sample> samples;
  for (const auto& q : joints) samples.push_back(observe(model, xi, setup, q, "identification", opt.noise));
  const PoseBox box = model.workspace_box();
  const Eigen::VectorXd centre = (box.lower + box.upper) / 2;
  for (const auto& q : rotation_set(model, geometry, centre, model.pose_dim() - 1, 20))
    samples.push_back(observe(model, xi, setup, q, std::string(sets::kBaseRotation), opt.noise));
  for (const auto& q : equal_displacement_set(model, geometry, centre, 0.2, 20))
    samples.push_back(observe(model, xi, setup, q, std::string(sets::kBaseTranslation), opt.noise));
  FrameUnknowns unknowns;
  unknowns.reference = setup;
  const TermContext context{model, xi, samples, unknowns};
  std::vector<const Sample*> identification;
  for (std::size_t k = 0; k < joints.size(); ++k) identification.push_back(&samples[k]);
  std::vector<ResidualBlock> blocks;
  for (const auto& term : terms) {
    const auto b = term->blocks(context, identification);
    blocks.insert(blocks.end(), b.begin(), b.end());
  }
  return analyse_blocks(blocks, geometry, static_cast<int>(joints.size()), unknowns.start());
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
  cmd->add_option("--method", opt->method,
                  "An identifier plugin (jacobian, ikm, legs, ...), joint (ikm+legs) or a mixture a+b");
  cmd->add_option("--poses", opt->poses, "CSV of poses, as for `pmcal eval ... ikm`")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--geometry", opt->geometry, "Geometry YAML (default: nominal)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--sigma-direction", opt->noise.leg_direction,
                  "Leg direction noise (rad) that whitens the residuals")
      ->check(CLI::PositiveNumber & kFinite);
  cmd->add_option("--sigma-line", opt->noise.leg_moment, "Leg line position noise (m)")
      ->check(CLI::PositiveNumber & kFinite);
  cmd->add_option("--sigma-board-position", opt->noise.board_position, "Board position noise (m)")
      ->check(CLI::PositiveNumber & kFinite);
  cmd->add_option("--sigma-board-angle", opt->noise.board_angle, "Board angle noise (rad)")
      ->check(CLI::PositiveNumber & kFinite);
  cmd->add_option("--camera-distance", opt->camera_distance,
                  "Distance (m) of the imagined camera from the workspace centre, along +x_B")
      ->check(CLI::PositiveNumber & kFinite);
  cmd->add_flag("--json", opt->json, "Print JSON");
  return [&globals, opt]() {
    const auto model = globals.loader().load_mechanism(opt->mechanism);
    const ParameterSet geometry = load_geometry(*model, opt->geometry);
    const CsvTable table = CsvTable::read(opt->poses);
    const auto columns = table.columns(model->pose_names());
    std::vector<Eigen::VectorXd> joints;
    for (std::size_t row = 0; row < table.rows(); ++row) {
      try {
        joints.push_back(ikm_within_strokes(*model, geometry, table.numbers(row, columns)));
      } catch (const WorkspaceError& e) {
        throw WorkspaceError(fmt::format("{}: {}", table.where(row), e.what()));
      }
    }
    PMCAL_THROW_UNLESS(!joints.empty(), InputError, "{}: no poses", table.source());
    const auto terms = load_terms(globals.loader(), opt->method);
    const IdentifiabilityReport report = report_for(*model, geometry, terms, joints, *opt);
    // What a rich pose set identifies, to name what this one loses.
    std::mt19937_64 rng(1);
    const IdentifiabilityReport reference = report_for(
        *model, geometry, terms,
        [&] {
          std::vector<Eigen::VectorXd> q;
          for (const auto& X : sample_workspace(*model, geometry, 100, rng))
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
