// Campaign configuration: the experiment's own fields, the built-in default and
// the combinations compared (experiment.hpp).
#include <fmt/format.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/core/yaml.hpp"
#include "pmcal/experiment/experiment.hpp"
#include "pmcal/identification/method.hpp"
#include "package_report.hpp"
#include "yaml_fields.hpp"

namespace pmcal {

namespace fs = std::filesystem;
using internal::as_double;
using internal::as_int;
using internal::as_string;
using internal::where;

namespace {

constexpr int kMaxTrials = 100'000;  // docs/formats.md, "Limits and refusals"
constexpr int kMaxThreads = 1024;

const std::set<std::string>& experiment_fields() {
  static const std::set<std::string> f = {"methods",      "proposed",     "trials",
                                          "noise_scales", "noise_scaled", "image_threads",
                                          "scale_sd"};
  return f;
}

/// Reads the experiment's own fields into `c` and checks the methods (loading their plugins).
void read_experiment_fields(const PluginLoader& loader, const YAML::Node& doc, const fs::path& file,
                            ExperimentConfig& c) {
  if (const YAML::Node m = doc["methods"]) {
    PMCAL_THROW_UNLESS(m.IsSequence() && m.size() > 0, InputError,
                       "{}: field 'methods' must be a non-empty list", where(file, m));
    c.methods.clear();
    for (const auto& n : m) c.methods.push_back(as_string(n, file, "methods"));
  } else {
    // Without the field: the mixtures, and after ikm every method plugin that supports
    // the mechanism (found on the plugin path).
    std::vector<std::string> with_plugins = {c.methods.front()};
    for (const auto& plugin : method_plugins_for(loader, *c.session.model))
      with_plugins.push_back(plugin->name());
    with_plugins.insert(with_plugins.end(), c.methods.begin() + 1, c.methods.end());
    c.methods = with_plugins;
  }
  if (doc["proposed"]) c.proposed = as_string(doc["proposed"], file, "proposed");
  if (doc["trials"]) c.trials = as_int(doc["trials"], file, "trials", 1, kMaxTrials);
  if (doc["image_threads"])
    c.image_threads = as_int(doc["image_threads"], file, "image_threads", 0, kMaxThreads);
  if (const YAML::Node n = doc["scale_sd"]) {
    const std::string v = as_string(n, file, "scale_sd");
    PMCAL_THROW_UNLESS(v == "true" || v == "false", InputError,
                       "{}: field 'scale_sd' must be true or false, got '{}'", where(file, n), v);
    c.scale_sd = v == "true";
  }
  if (const YAML::Node n = doc["noise_scales"]) {
    PMCAL_THROW_UNLESS(n.IsSequence() && n.size() > 0, InputError,
                       "{}: field 'noise_scales' must be a non-empty list of factors",
                       where(file, n));
    c.noise_scales.clear();
    for (const auto& v : n) {
      c.noise_scales.push_back(as_double(v, file, "noise_scales"));
      PMCAL_THROW_UNLESS(c.noise_scales.back() >= 0, InputError,
                         "{}: 'noise_scales' must not be negative", where(file, v));
    }
  }
  if (const YAML::Node n = doc["noise_scaled"]) {
    c.noise_scaled = as_string(n, file, "noise_scaled");
    PMCAL_THROW_UNLESS(
        c.noise_scaled == "all" || c.noise_scaled == "legs" || c.noise_scaled == "boards",
        InputError, "{}: field 'noise_scaled' must be all, legs or boards, got '{}'",
        where(file, n), c.noise_scaled);
  }
  c.noise_matched =
      c.session.images &&
      (!doc["noise"] || (doc["noise"].IsScalar() && doc["noise"].Scalar() == "matched"));
  PMCAL_THROW_UNLESS(
      c.session.images || !doc["noise"] || doc["noise"].IsMap(), InputError,
      "{}: 'noise: matched' needs 'measurement: images' (the noise is matched to the "
      "observers of trial 0); give the four levels for direct measurement",
      where(file, doc["noise"]));
  std::set<std::string> seen;
  for (const std::string& m : c.methods) {
    const YAML::Node node = doc["methods"] ? doc["methods"] : doc;
    PMCAL_THROW_UNLESS(seen.insert(m).second, InputError, "{}: method '{}' is listed twice",
                       where(file, node), m);
    std::shared_ptr<const Method> method;
    try {
      method = load_method(loader, m);
    } catch (const Error& e) {
      throw InputError(
          fmt::format("{}: unknown method '{}' in 'methods': {}", where(file, node), m, e.what()));
    }
    try {
      method->check_supports(*c.session.model);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}", where(file, node), e.what()));
    }
    add_method_pose_sets(c.session, *method, where(file, node));
  }
  PMCAL_THROW_UNLESS(seen.count(c.proposed), InputError,
                     "{}: the proposed method '{}' (field 'proposed') is not one of 'methods'",
                     where(file, doc["proposed"] ? doc["proposed"] : doc), c.proposed);
}

}  // namespace

fs::path default_experiment_file() { return pmcal_data_file("experiments/default.yaml"); }

const std::string& default_experiment_text() {
  static const std::string text = read_text_file(default_experiment_file());
  return text;
}

namespace {

/// `c.text`, read from `file`, parsed into c's session and experiment fields.
void parse_experiment(const PluginLoader& loader, const fs::path& file, ExperimentConfig& c) {
  const YAML::Node doc = parse_yaml(c.text, file.string());
  PMCAL_THROW_UNLESS(doc.IsMap(), InputError, "{}: an experiment configuration must be a YAML map",
                     file.string());
  c.session = parse_session(loader, doc, file, experiment_fields());
  read_experiment_fields(loader, doc, file, c);
  internal::PackageReport package = internal::package_report(loader, *c.session.model);
  c.package_combinations = std::move(package.compared_combinations);
  c.published = std::move(package.published);
}

}  // namespace

ExperimentConfig default_experiment(const PluginLoader& loader) {
  ExperimentConfig c;  // c.file stays empty: results.json says "the default experiment"
  c.text = default_experiment_text();
  parse_experiment(loader, default_experiment_file(), c);
  return c;
}

ExperimentConfig read_experiment_config(const PluginLoader& loader, const fs::path& file) {
  ExperimentConfig c;
  c.file = file;
  c.text = read_structured_file(file, TextFormat::kYaml, "experiment file");
  parse_experiment(loader, file, c);
  return c;
}

std::vector<Combination> compared_combinations(const ExperimentConfig& config,
                                               const IdentifiabilityReport* report) {
  if (!config.package_combinations.empty()) return config.package_combinations;
  return report ? report->identifiable : std::vector<Combination>{};
}

}  // namespace pmcal
