// pmcal urdf export | import: a mechanism's geometry to and from a URDF (docs/urdf.md).
#include <iostream>

#include <fmt/format.h>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/urdf/urdf.hpp"

namespace pmcal::cli {

namespace {

struct UrdfOptions {
  std::string mechanism;
  std::filesystem::path geometry, input, output;
  double tolerance = UrdfImportOptions{}.tolerance;
};

/// The version of the mechanism plugin `name` that the loader would load, or "".
std::string plugin_version(const PluginLoader& loader, const std::string& name) {
  for (const PluginRecord& record : loader.list())
    if (record.kind == PluginKind::kMechanism && record.name == name) return record.version;
  return "";
}

}  // namespace

Action add_urdf_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<UrdfOptions>();
  CLI::App* cmd = app.add_subcommand(
      "urdf", "Write a mechanism's geometry as a URDF, or read it back (docs/urdf.md)");
  cmd->require_subcommand(1);

  CLI::App* out = cmd->add_subcommand(
      "export", "Write the URDF of a geometry, drawn at the centre of the workspace");
  out->add_option("mechanism", opt->mechanism, "Mechanism plugin name (see `pmcal plugins`)")
      ->required();
  out->add_option("--geometry", opt->geometry, "Geometry YAML (default: the nominal geometry)")
      ->check(CLI::ExistingFile);
  out->add_option("-o,--output", opt->output, "URDF file to write")->required();

  CLI::App* in = cmd->add_subcommand(
      "import", "Read the geometry a URDF written by `pmcal urdf export` stands for");
  in->add_option("urdf", opt->input, "URDF file; its <pmcal> element names the mechanism")
      ->required()
      ->check(CLI::ExistingFile);
  in->add_option("-o,--output", opt->output, "Geometry YAML to write")->required();
  in->add_option("--tolerance", opt->tolerance,
                 "Largest disagreement accepted between values of the file, and largest gap of "
                 "a loop closure (m, rad)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber & kFinite);

  return [&globals, opt, out, in]() {
    const PluginLoader loader = globals.loader();
    if (out->parsed()) {
      const auto model = loader.load_mechanism(opt->mechanism);
      const ParameterSet geometry = load_geometry(*model, opt->geometry);
      UrdfExportOptions options;
      options.mechanism_version = plugin_version(loader, opt->mechanism);
      export_urdf(*model, geometry, opt->output, options);
      return 0;
    }
    const UrdfHeader header = read_urdf_header(opt->input);
    std::shared_ptr<const MechanismModel> model;
    try {
      model = loader.load_mechanism(header.mechanism);
    } catch (const PluginError& e) {
      throw InputError(fmt::format("URDF '{}' names mechanism '{}': {}", opt->input.string(),
                                   header.mechanism, e.what()));
    }
    const ParameterSet geometry =
        import_urdf(*model, opt->input, UrdfImportOptions{opt->tolerance});
    const std::string version = plugin_version(loader, header.mechanism);
    if (!header.mechanism_version.empty() && header.mechanism_version != version)
      std::cerr << fmt::format(
          "pmcal: note: '{}' was written by mechanism plugin {} {}, read by {}\n",
          opt->input.string(), header.mechanism, header.mechanism_version, version);
    geometry.save_yaml(opt->output);
    return 0;
  };
}

}  // namespace pmcal::cli
