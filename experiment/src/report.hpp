// The report of a campaign: summary statistics, results.json, CSV tables,
// report.md and the plots of scripts/pmcal_report.py.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

namespace pmcal::internal {

/// Adds the summary to `results`, writes every file of the report into `dir`
/// (atomically) and returns the printed tables.
std::string write_report(nlohmann::json& results, const std::filesystem::path& dir,
                         std::ostream* log);

}  // namespace pmcal::internal
