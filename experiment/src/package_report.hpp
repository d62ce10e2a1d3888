// A mechanism package's report settings, report.yaml (docs/experiments.md): the
// parameter combinations its experiments compare and published figures to print
// beside the report's tables.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pmcal/identification/identifiability.hpp"

namespace pmcal::internal {

struct PackageReport {
  std::vector<Combination> compared_combinations;  ///< empty: the identifiable ones
  /// Lines printed under Table II or III ("table_ii", "table_iii").
  std::map<std::string, std::string> published;
};

/// Reads `file`; InputError naming the file, line and field on any error.
PackageReport read_package_report(const std::filesystem::path& file);

/// The report.yaml of `mechanism`'s package (found by the default plugin search
/// path); empty settings if it ships none.
PackageReport package_report(const std::string& mechanism);

}  // namespace pmcal::internal
