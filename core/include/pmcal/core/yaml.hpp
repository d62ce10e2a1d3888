// Reading YAML input files: bounded (io.hpp), with syntax errors and duplicate keys
// refused at their line. Every YAML file pmcal reads goes through these.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include <yaml-cpp/yaml.h>

namespace pmcal {

/// Parses `text` (from `source`, named in errors): InputError for a document nested
/// too deep or too large (check_nesting_depth), invalid YAML, or a map that gives a
/// key twice (yaml-cpp keeps both and lookups see only the first).
YAML::Node parse_yaml(const std::string& text, std::string_view source);

/// parse_yaml() of read_structured_file(file); `what` names the file's role.
YAML::Node load_yaml_file(const std::filesystem::path& file, std::string_view what);

/// Throws InputError naming `source` and the lines if a map below `root` gives a key
/// twice, or if the tree (aliases expanded) has more than kMaxStructuredItems nodes.
void check_unique_keys(const YAML::Node& root, std::string_view source);

}  // namespace pmcal
