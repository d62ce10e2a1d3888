// Small helpers to read YAML fields with errors naming the file, line and field.
#pragma once

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <limits>
#include <set>
#include <string>

#include "pmcal/core/error.hpp"

namespace pmcal::internal {

inline std::string where(const std::filesystem::path& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return file.string();
  return fmt::format("{}:{}", file.string(), mark.line + 1);
}

/// Throws unless `node` is a map whose keys are all in `known`.
inline void check_map(const YAML::Node& node, const std::filesystem::path& file,
                      const std::string& field, const std::set<std::string>& known) {
  PMCAL_THROW_UNLESS(node.IsMap(), InputError, "{}: field '{}' must be a map", where(file, node),
                     field);
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (known.count(key)) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw InputError(fmt::format("{}: unknown field '{}{}' (expected one of: {})",
                                 where(file, kv.first), field.empty() ? "" : field + ".", key,
                                 list));
  }
}

inline double as_double(const YAML::Node& node, const std::filesystem::path& file,
                        const std::string& field) {
  try {
    const double v = node.as<double>();
    PMCAL_THROW_UNLESS(std::isfinite(v), InputError, "");
    return v;
  } catch (const std::exception&) {
    throw InputError(fmt::format("{}: field '{}' must be a finite number, got '{}'",
                                 where(file, node), field,
                                 node.IsScalar() ? node.Scalar() : std::string("(not a scalar)")));
  }
}

inline int as_int(const YAML::Node& node, const std::filesystem::path& file,
                  const std::string& field, int lower = 0,
                  int upper = std::numeric_limits<int>::max()) {
  int v = 0;
  try {
    v = node.as<int>();
  } catch (const std::exception&) {
    throw InputError(fmt::format("{}: field '{}' must be an integer, got '{}'", where(file, node),
                                 field,
                                 node.IsScalar() ? node.Scalar() : std::string("(not a scalar)")));
  }
  PMCAL_THROW_UNLESS(v >= lower, InputError, "{}: field '{}' must be at least {}, got {}",
                     where(file, node), field, lower, v);
  PMCAL_THROW_UNLESS(v <= upper, InputError, "{}: field '{}' must be at most {}, got {}",
                     where(file, node), field, upper, v);
  return v;
}

inline std::string as_string(const YAML::Node& node, const std::filesystem::path& file,
                             const std::string& field) {
  PMCAL_THROW_UNLESS(node.IsScalar(), InputError, "{}: field '{}' must be a string",
                     where(file, node), field);
  return node.Scalar();
}

}  // namespace pmcal::internal
