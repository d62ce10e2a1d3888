#include <iostream>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "pmcal/identification/calibrate.hpp"
#include "pmcal/identification/dataset.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/identification/method.hpp"
#include "pmcal/identification/outliers.hpp"
#include "pmcal/urdf/urdf.hpp"

namespace pmcal::cli {

namespace {

struct CalibrateOptions {
  std::filesystem::path dataset, output = "result.yaml", geometry;
  std::string method = "jacobian", robust, robust_legs;
  bool scale_sd = false, no_consistency = false;
};

IdentifyOptions parse_robust(const std::string& spec, const char* flag) {
  IdentifyOptions options;
  if (spec.empty()) return options;
  const auto colon = spec.find(':');
  options.robust_loss = spec.substr(0, colon);
  if (colon != std::string::npos) {
    try {
      std::size_t used = 0;
      options.robust_scale = std::stod(spec.substr(colon + 1), &used);
      PMCAL_THROW_UNLESS(used == spec.size() - colon - 1 && options.robust_scale > 0, InputError, "");
    } catch (const std::exception&) {
      throw InputError(fmt::format("{} '{}': the scale after ':' must be a positive number", flag, spec));
    }
  }
  PMCAL_THROW_UNLESS(options.robust_loss == "huber" || options.robust_loss == "cauchy", InputError,
                     "{} '{}': expected huber:SCALE or cauchy:SCALE", flag, spec);
  return options;
}

std::string gaps_yaml(const char* key, const DisplacementGaps& g) {
  return fmt::format("  {}: {{pairs: {}, mean: {}, rms: {}, max_abs: {}}}\n", key, g.stats.count,
                     format_double(g.stats.mean), format_double(g.stats.rms), format_double(g.stats.max_abs));
}

/// The least-squares part of the result file: base parameters with their sd,
/// combinations, correlation, observability and residuals.
std::string identification_yaml(const Identification& id) {
  std::string out = "identified:  # the base parameters; the others keep their nominal values\n";
  const Eigen::VectorXd sd = id.standard_deviations();
  for (std::size_t i = 0; i < id.estimated.size(); ++i) {
    const auto k = id.estimated[i];
    out += fmt::format("  {}: {{value: {}, sd: {}, nominal: {}}}\n", id.geometry.info()[k].name,
                       format_double(id.geometry.values()[static_cast<Eigen::Index>(k)]),
                       format_double(sd[static_cast<Eigen::Index>(i)]), format_double(id.geometry.info()[k].nominal));
  }
  out += "combinations:  # identifiable: value and standard deviation\n";
  for (const auto& c : id.combinations)
    out += fmt::format("  - {{combination: \"{}\", value: {}, sd: {}}}\n", c.combination.text(),
                       format_double(c.value), format_double(c.sd));
  out += "unidentifiable:\n";
  for (const auto& c : id.identifiability.unidentifiable) out += fmt::format("  - \"{}\"\n", c.text());
  out += "correlation:\n";
  const Eigen::MatrixXd corr = id.correlation();
  for (Eigen::Index i = 0; i < corr.rows(); ++i) {
    std::vector<std::string> row;
    for (Eigen::Index j = 0; j < corr.cols(); ++j) row.push_back(fmt::format("{:.4f}", corr(i, j)));
    out += fmt::format("  - [{}]\n", fmt::join(row, ", "));
  }
  const auto& o = id.identifiability.indices;
  out += fmt::format("observability: {{O1: {}, O2: {}, O3: {}, O4: {}}}\n", format_double(o.O1),
                     format_double(o.O2), format_double(o.O3), format_double(o.O4));
  out += fmt::format("singular_values: [{}]\n", fmt::join(id.identifiability.singular_values, ", "));
  out += fmt::format("residuals: {{count: {}, initial_cost: {}, final_cost: {}, variance_factor: {}, "
                     "downweighted_blocks: {}}}\n",
                     id.residuals, format_double(id.initial_cost), format_double(id.final_cost),
                     format_double(id.variance_factor), id.downweighted.size());
  if (!id.groups.empty()) {
    out += "terms:  # per error term: chi-square, its share of the dof, variance factor, weight\n";
    for (const GroupFit& g : id.groups)
      out += fmt::format("  - {{term: {}, blocks: {}, residuals: {}, chi2: {}, redundancy: {}, "
                         "variance_factor: {}, weight: {}, downweighted: {}}}\n",
                         g.name, g.blocks, g.residuals, format_double(g.chi2), format_double(g.redundancy),
                         format_double(g.variance_factor), format_double(g.weight), g.downweighted.size());
  }
  out += fmt::format("sd_scaled_by_variance_factor: {}\n", id.sd_scaled ? "true" : "false");
  out += "warnings:\n";
  for (const std::string& w : id.warnings) out += fmt::format("  - \"{}\"\n", w);
  return out;
}

/// A method without covariance: its estimates and its own diagnostics.
std::string estimates_yaml(const MethodResult& r, const ParameterSet& nominal) {
  std::string out = "identified:  # the others keep their nominal values\n";
  for (const std::string& name : r.estimated)
    out += fmt::format("  {}: {{value: {}, nominal: {}}}\n", name, format_double(r.geometry.value(name)),
                       format_double(nominal.value(name)));
  out += fmt::format("covariance: none  # the '{}' method gives no covariance\n", r.method);
  return out;
}

std::string validation_yaml(const CalibrationValidation& v) {
  if (v.gaps_identified.stats.count == 0) return "";
  std::string out = fmt::format("validation:  # end-effector displacement gaps on the '{}' set (m)\n", v.validation_set);
  out += gaps_yaml("nominal", v.gaps_nominal);
  out += gaps_yaml("identified", v.gaps_identified);
  if (v.prediction_identified)
    out += fmt::format("  prediction:  # board positions on held-out poses, measured vs DKM (m)\n"
                       "    nominal: {{mean: {}, rms: {}, max: {}}}\n    identified: {{mean: {}, rms: {}, max: {}}}\n",
                       format_double(v.prediction_nominal->stats.mean), format_double(v.prediction_nominal->stats.rms),
                       format_double(v.prediction_nominal->stats.max_abs), format_double(v.prediction_identified->stats.mean),
                       format_double(v.prediction_identified->stats.rms), format_double(v.prediction_identified->stats.max_abs));
  if (v.line_identified)
    out += fmt::format("  straightness: {{nominal_rms: {}, identified_rms: {}}}\n",
                       format_double(v.line_nominal->rms), format_double(v.line_identified->rms));
  return out;
}

/// The result file: every figure of the run, in SI units.
std::string result_yaml(const MechanismModel& model, const ParameterSet& nominal, const MethodResult& r,
                        const CalibrationValidation& v, const std::filesystem::path& dataset,
                        const std::string& geometry_file) {
  std::string out = fmt::format("# pmcal calibrate: {} method on {}\nmechanism: {}\nmethod: {}\n",
                                r.method, dataset.string(), model.name(), r.method);
  out += fmt::format("dataset: {}\ngeometry: {}\nidentification_poses: {}\n", dataset.string(),
                     geometry_file, r.poses);
  out += r.identification ? identification_yaml(*r.identification) : estimates_yaml(r, nominal);
  if (!r.diagnostics.empty()) {
    std::vector<std::string> kv;
    for (const auto& [k, value] : r.diagnostics) kv.push_back(fmt::format("{}: {}", k, format_double(value)));
    out += fmt::format("diagnostics: {{{}}}\n", fmt::join(kv, ", "));
  }
  out += validation_yaml(v);
  if (!r.identification) return out;
  const Identification& id = *r.identification;
  out += fmt::format("downweighted_blocks: [{}]  # by the robust loss, in block order\n",
                     fmt::join(id.downweighted, ", "));
  std::vector<std::string> dropped;
  for (const GroupFit& g : id.groups)
    for (const std::string& label : g.downweighted) dropped.push_back(fmt::format("\"{}: {}\"", g.name, label));
  out += fmt::format("downweighted_observations: [{}]\n", fmt::join(dropped, ", "));
  out += fmt::format("at_bounds: [{}]  # parameters that ended on a physical bound\n",
                     fmt::join(id.at_bounds, ", "));
  out += fmt::format("solver: \"{}\"\n", id.solver_report);
  return out;
}

/// The files written with the result file (renamed into place before it), with a
/// 64-bit FNV-1a hash of each: a reader can tell a result from a mixed set.
std::string companions_yaml(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string out = "outputs:  # written with this file, which is put in place last\n";
  for (const auto& [name, content] : files) {
    if (content.empty()) continue;
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (const unsigned char c : content) h = (h ^ c) * 0x100000001b3ull;
    out += fmt::format("  - {{file: \"{}\", fnv1a64: \"{:016x}\"}}\n", name, h);
  }
  return out;
}

/// The method's camera pose, or, for a method that estimates none, the one located
/// from the identification set's board poses (none with fewer than 3).
std::optional<Setup> located_setup(const MechanismModel& model, const MethodResult& r,
                                   const std::vector<Sample>& samples) {
  const auto identification = select(samples, sets::kIdentification);
  int boards = 0;
  for (const Sample* s : identification) boards += s->board.has_value();
  if (r.setup) return *r.setup;
  if (boards >= 3) return initial_setup(model, r.geometry.values(), identification);
  return std::nullopt;
}

void print_summary(const MechanismModel& model, const MethodResult& r, const CalibrationValidation& v) {
  if (r.identification) {
    const Identification& id = *r.identification;
    std::cout << fmt::format("{}: {} method, {} identification poses, rank {} of {} free parameters\n",
                             model.name(), r.method, r.poses, id.identifiability.rank,
                             id.identifiability.parameters.size());
    for (const auto& c : id.combinations)
      std::cout << fmt::format("  {:<28} {:>12.6f} +- {:.6f}\n", c.combination.text(), c.value, c.sd);
  } else {
    std::cout << fmt::format("{}: {} method, {} identification poses, no covariance\n", model.name(),
                             r.method, r.poses);
    for (const std::string& name : r.estimated)
      std::cout << fmt::format("  {:<28} {:>12.6f}\n", name, r.geometry.value(name));
  }
  if (v.gaps_identified.stats.count > 0)
    std::cout << fmt::format("displacement gaps on '{}' (RMS): nominal {:.3f} mm, identified {:.3f} mm\n",
                             v.validation_set, 1e3 * v.gaps_nominal.stats.rms, 1e3 * v.gaps_identified.stats.rms);
  if (v.prediction_identified)
    std::cout << fmt::format("held-out prediction error (RMS): nominal {:.3f} mm, identified {:.3f} mm\n",
                             1e3 * v.prediction_nominal->stats.rms, 1e3 * v.prediction_identified->stats.rms);
  if (r.identification) {
    for (const GroupFit& g : r.identification->groups)
      if (!g.downweighted.empty())
        std::cout << fmt::format("{} term: {} observation(s) down-weighted by the robust loss: {}\n", g.name,
                                 g.downweighted.size(), fmt::join(g.downweighted, "; "));
    for (const std::string& w : r.identification->warnings) std::cout << "warning: " << w << "\n";
  }
  if (r.identification && !r.identification->at_bounds.empty())
    std::cout << fmt::format("warning: ended on a physical bound: {}\n", fmt::join(r.identification->at_bounds, ", "));
}

}  // namespace

Action add_calibrate_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Identify a mechanism's geometry from a dataset");
  cmd->add_option("dataset", opt->dataset, "Dataset directory (docs/dataset.md)")->required();
  cmd->add_option("--method", opt->method,
                  "A method plugin (`pmcal plugins` lists them), an identifier "
                  "plugin (jacobian, ikm, legs, ...), joint (ikm+legs) or a mixture a+b");
  cmd->add_option("--robust", opt->robust, "Robust loss, huber:SCALE or cauchy:SCALE (in standard deviations)");
  cmd->add_option("--robust-legs", opt->robust_legs,
                  "Robust loss on each leg observation of a mixture with board terms (joint, "
                  "ikm+jacobian), huber:SCALE or cauchy:SCALE");
  cmd->add_flag("--scale-sd", opt->scale_sd,
                "Scale the standard deviations by sqrt(variance factor) (default: not scaled)");
  cmd->add_flag("--no-consistency", opt->no_consistency,
                "In a mixture, do not down-weight leg terms whose variance factor fails the "
                "chi-square test against the boards'");
  cmd->add_option("--geometry", opt->geometry,
                  "Nominal geometry, YAML or URDF (default: the dataset's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", opt->output, "Result file; the calibrated geometry goes beside it");
  return [&globals, opt]() {
    IdentifyOptions options = parse_robust(opt->robust, "--robust");
    if (!opt->robust_legs.empty()) {
      const IdentifyOptions legs = parse_robust(opt->robust_legs, "--robust-legs");
      options.group_loss = legs.robust_loss;
      options.group_loss_scale = legs.robust_scale;
    }
    options.scale_sd = opt->scale_sd;
    options.consistency = !opt->no_consistency;
    const std::string mechanism = read_dataset_mechanism(opt->dataset);
    const auto model = globals.loader().load_mechanism(mechanism);
    const Dataset data = read_dataset(opt->dataset, model->num_actuators());
    const std::filesystem::path geometry_file = opt->geometry.empty() ? data.geometry_file : opt->geometry;
    const bool from_urdf = geometry_file.extension() == ".urdf";
    const ParameterSet nominal =
        from_urdf ? import_urdf(*model, geometry_file) : load_geometry(*model, geometry_file);
    check_joint_strokes(data, nominal, geometry_file.string());
    check_dataset_rows(data, *model, nominal);
    // Checked and locked before the long work; the files are staged, then renamed beside
    // each other, result.yaml last (docs/formats.md "Outputs").
    OutputTransaction tx(opt->output, {.kind = OutputKind::kFiles, .what = "result file"});
    const std::filesystem::path out_dir = opt->output.parent_path().empty() ? "." : opt->output.parent_path();
    const std::string geometry_name = opt->output.stem().string() + "-geometry.yaml";
    const std::string urdf_name = opt->output.stem().string() + ".urdf";
    const std::filesystem::path geometry_out = out_dir / geometry_name;
    const auto method = load_method(globals.loader(), opt->method);
    method->check_supports(*model);
    MethodOptions method_options;
    method_options.identify = options;
    const MethodResult r = method->run(*model, nominal, data.samples, method_options);
    const std::optional<Setup> setup = located_setup(*model, r, data.samples);
    const CalibrationValidation v = validate_calibration(
        *model, nominal.values(), r.geometry.values(), setup.value_or(Setup{}), data.samples);
    const std::vector<std::string> outliers =
        setup ? board_outlier_warnings(*model, r.geometry.values(), *setup, data)
              : std::vector<std::string>();

    // Everything is formatted before the first file is written.
    const std::string calibrated = r.geometry.to_yaml();
    const std::string urdf = from_urdf ? urdf_string(*model, r.geometry) : "";
    std::string result = result_yaml(*model, nominal, r, v, opt->dataset, geometry_file.string());
    result += "outlier_rows:  # board beyond 5 robust sd of the identified model's prediction\n";
    for (const std::string& w : outliers) result += fmt::format("  - \"{}\"\n", w);
    result += companions_yaml({{geometry_name, calibrated}, {urdf_name, urdf}});
    tx.write(geometry_name, calibrated);
    if (from_urdf) tx.write(urdf_name, urdf);
    tx.write(opt->output.filename(), result);
    tx.commit();

    print_summary(*model, r, v);
    for (const std::string& w : outliers) std::cout << "warning: " << w << "\n";
    std::cout << (r.identification ? fmt::format("variance factor {:.3f}; ", r.identification->variance_factor)
                                   : std::string())
              << fmt::format("wrote {} and {}\n", opt->output.string(), geometry_out.string());
    return 0;
  };
}

}  // namespace pmcal::cli
