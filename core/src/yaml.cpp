#include "pmcal/core/yaml.hpp"

#include <unordered_map>
#include <vector>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"

namespace pmcal {

void check_unique_keys(const YAML::Node& root, std::string_view source) {
  // An explicit stack: aliases can make the tree deeper than the text.
  std::vector<YAML::Node> stack = {root};
  std::size_t visited = 0;
  while (!stack.empty()) {
    const YAML::Node node = stack.back();
    stack.pop_back();
    PMCAL_THROW_UNLESS(++visited <= kMaxStructuredItems, InputError,
                       "{}: more than {} nodes once aliases are expanded; pmcal refuses larger "
                       "documents",
                       source, kMaxStructuredItems);
    if (node.IsSequence()) {
      for (const YAML::Node& item : node) stack.push_back(item);
    } else if (node.IsMap()) {
      std::unordered_map<std::string, int> lines;
      for (const auto& kv : node) {
        const int line = kv.first.Mark().line + 1;
        PMCAL_THROW_UNLESS(kv.first.IsScalar(), InputError,
                           "{}:{}: a key must be plain text, not a list, a map or null", source,
                           line);
        const auto [it, inserted] = lines.emplace(kv.first.Scalar(), line);
        PMCAL_THROW_UNLESS(inserted, InputError,
                           "{}:{}: duplicate key '{}' (first given at line {}); a key may appear "
                           "once in a map",
                           source, line, kv.first.Scalar(), it->second);
        stack.push_back(kv.second);
      }
    }
  }
}

YAML::Node parse_yaml(const std::string& text, std::string_view source) {
  check_nesting_depth(text, source, TextFormat::kYaml);
  YAML::Node doc;
  try {
    doc = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}: not valid YAML: {}", source, e.mark.line + 1, e.msg));
  }
  check_unique_keys(doc, source);
  return doc;
}

YAML::Node load_yaml_file(const std::filesystem::path& file, std::string_view what) {
  return parse_yaml(read_structured_file(file, TextFormat::kYaml, what), file.string());
}

}  // namespace pmcal
