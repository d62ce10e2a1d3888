#include "package_report.hpp"

#include <algorithm>

#include <fmt/ranges.h>

#include "pmcal/core/io.hpp"
#include "pmcal/core/yaml.hpp"
#include "pmcal/loader/loader.hpp"
#include "yaml_fields.hpp"

namespace pmcal::internal {

namespace fs = std::filesystem;

namespace {

Combination combination(const YAML::Node& node, const fs::path& file, const std::string& field,
                        const std::vector<std::string>& parameters) {
  PMCAL_THROW_UNLESS(node.IsMap() && node.size() > 0, InputError,
                     "{}: field '{}' must be a map of parameter names to coefficients, "
                     "e.g. {{H: 1, D: -1}}",
                     where(file, node), field);
  Combination c;
  for (const auto& kv : node) {
    const std::string name = as_string(kv.first, file, field);
    PMCAL_THROW_UNLESS(std::find(parameters.begin(), parameters.end(), name) != parameters.end(),
                       InputError, "{}: field '{}': '{}' is not a parameter of the mechanism ({})",
                       where(file, kv.first), field, name, fmt::join(parameters, ", "));
    c.terms.emplace_back(name, as_double(kv.second, file, field + "." + name));
  }
  return c;
}

}  // namespace

PackageReport read_package_report(const fs::path& file, const std::vector<std::string>& parameters) {
  const YAML::Node doc = load_yaml_file(file, "package report file");
  check_map(doc, file, "", {"compared_combinations", "published"});
  PackageReport r;
  if (const YAML::Node list = doc["compared_combinations"]) {
    PMCAL_THROW_UNLESS(list.IsSequence(), InputError,
                       "{}: field 'compared_combinations' must be a list of combinations",
                       where(file, list));
    for (std::size_t k = 0; k < list.size(); ++k)
      r.compared_combinations.push_back(
          combination(list[k], file, fmt::format("compared_combinations[{}]", k), parameters));
  }
  if (const YAML::Node p = doc["published"]) {
    check_map(p, file, "published", {"table_ii", "table_iii"});
    for (const auto& kv : p)
      r.published[kv.first.Scalar()] =
          as_string(kv.second, file, "published." + kv.first.Scalar());
  }
  return r;
}

PackageReport package_report(const PluginLoader& loader, const MechanismModel& model) {
  if (const auto file = mechanism_data_file(loader, model.name(), "report.yaml")) {
    const ParameterSet nominal = model.nominal();
    std::vector<std::string> names;
    for (const ParameterInfo& p : nominal.info()) names.push_back(p.name);
    return read_package_report(*file, names);
  }
  return {};
}

}  // namespace pmcal::internal
