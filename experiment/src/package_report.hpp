// A mechanism package's report settings, report.yaml (docs/experiments.md): the
// parameter combinations its experiments compare and published figures to print
// beside the report's tables.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/identification/identifiability.hpp"
#include "pmcal/loader/loader.hpp"

namespace pmcal::internal {

struct PackageReport {
  std::vector<Combination> compared_combinations;  ///< empty: the identifiable ones
  /// Lines printed under Table II or III ("table_ii", "table_iii").
  std::map<std::string, std::string> published;
};

/// Reads `file`; InputError naming the file, line and field on any error, a term
/// that is not one of `parameters` (the mechanism's) included.
PackageReport read_package_report(const std::filesystem::path& file,
                                  const std::vector<std::string>& parameters);

/// The report.yaml of the package of `model` (found by `loader`, as its scene and
/// experiment are); empty settings if it ships none.
PackageReport package_report(const PluginLoader& loader, const MechanismModel& model);

}  // namespace pmcal::internal
