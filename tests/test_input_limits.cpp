// The bounds checked before a recursive parser sees a file (pmcal/core/io.hpp,
// yaml.hpp): what they refuse, and that what they accept is what the parsers read.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/core/yaml.hpp"

namespace fs = std::filesystem;
using pmcal::InputError;
using pmcal::TextFormat;
using pmcal::check_nesting_depth;

namespace {

/// Depth of a YAML tree: a scalar is 1, a collection one more than its deepest child.
int tree_depth(const YAML::Node& node) {
  int deepest = 0;
  if (node.IsSequence())
    for (const auto& item : node) deepest = std::max(deepest, tree_depth(item));
  if (node.IsMap())
    for (const auto& kv : node) deepest = std::max(deepest, tree_depth(kv.second));
  return deepest + 1;
}

std::string flow(int levels) { return std::string(levels, '[') + "1" + std::string(levels, ']'); }

std::string block(int levels) {
  std::string s;
  for (int i = 0; i < levels; ++i) s += std::string(2 * i, ' ') + "k:\n";
  return s + std::string(2 * levels, ' ') + "1\n";
}

std::string xml(int levels) {
  std::string s;
  for (int i = 0; i < levels; ++i) s += "<a>";
  for (int i = 0; i < levels; ++i) s += "</a>";
  return s;
}

}  // namespace

TEST_CASE("YAML nesting: the bound is the depth of the tree yaml-cpp builds") {
  // 63 flow lists around a scalar: a tree 64 deep, the most accepted.
  const YAML::Node ok = pmcal::parse_yaml(flow(63), "f.yaml");
  CHECK(tree_depth(ok) == 64);
  CHECK_THROWS_WITH(pmcal::parse_yaml(flow(64), "f.yaml"),
                    Catch::Contains("f.yaml:1") && Catch::Contains("deeper than 64"));
  // Block maps: 63 keys nested by indentation, then a scalar on line 64.
  CHECK(tree_depth(pmcal::parse_yaml(block(63), "b.yaml")) == 64);
  CHECK_THROWS_WITH(pmcal::parse_yaml(block(64), "b.yaml"), Catch::Contains("b.yaml:65"));
  // "- - x": one level per indicator.
  std::string dashes;
  for (int i = 0; i < 63; ++i) dashes += "- ";
  CHECK(tree_depth(pmcal::parse_yaml(dashes + "x\n", "d.yaml")) == 64);
  CHECK_THROWS_AS(pmcal::parse_yaml("- " + dashes + "x\n", "d.yaml"), InputError);
}

TEST_CASE("YAML nesting: brackets that open nothing are not counted") {
  const std::string brackets(200, '[');
  const std::string text = "quoted: \"" + brackets + "\"\n" +            // in a double-quoted scalar
                           "single: '" + brackets + "'\n" +              // in a single-quoted one
                           "plain: a" + brackets + "\n" +                // inside a plain scalar
                           "comment: 1  # " + brackets + "\n" +          // in a comment
                           "literal: |\n  " + brackets + "\n" +          // in a block scalar
                           "  " + std::string(200, ' ') + "deep text\n"  // indented text in it
                           "after: 2\n";
  const YAML::Node doc = pmcal::parse_yaml(text, "t.yaml");
  CHECK(doc["quoted"].Scalar() == brackets);
  CHECK(doc["plain"].Scalar() == "a" + brackets);
  CHECK(doc["after"].as<int>() == 2);
}

TEST_CASE("YAML: duplicate and non-text keys are refused with their lines") {
  CHECK_THROWS_WITH(pmcal::parse_yaml("a:\n  x: 1\n  y: 2\n  x: 3\n", "g.yaml"),
                    Catch::Contains("g.yaml:4") && Catch::Contains("'x'") &&
                        Catch::Contains("line 2"));
  CHECK_THROWS_WITH(pmcal::parse_yaml("- {a: 1, a: 2}\n", "g.yaml"), Catch::Contains("'a'"));
  // The same key in two maps is fine.
  CHECK(pmcal::parse_yaml("a: {x: 1}\nb: {x: 2}\n", "g.yaml")["b"]["x"].as<int>() == 2);
  CHECK_THROWS_WITH(pmcal::parse_yaml("? [a, b]\n: 1\n", "g.yaml"),
                    Catch::Contains("g.yaml:1") && Catch::Contains("plain text"));
}

TEST_CASE("YAML: aliases are counted as the nodes they expand to") {
  // 10^k nodes after k levels of ten aliases each.
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k <= 4; ++k) {
    text += fmt::format("a{}: &a{} [", k, k);
    for (int i = 0; i < 10; ++i) text += fmt::format("{}*a{}", i ? ", " : "", k - 1);
    text += "]\n";
  }
  CHECK_NOTHROW(pmcal::parse_yaml(text, "l.yaml"));  // about 1.1e5 nodes
  text += "a5: [*a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4]\n";
  CHECK_THROWS_WITH(pmcal::parse_yaml(text, "l.yaml"), Catch::Contains("aliases"));
}

TEST_CASE("YAML and JSON: the item bound") {
  std::string list = "[1";
  for (std::size_t i = 0; i <= pmcal::kMaxStructuredItems; ++i) list += ",1";
  list += "]";
  CHECK_THROWS_WITH(check_nesting_depth(list, "big.yaml", TextFormat::kYaml),
                    Catch::Contains("more than 1000000 items"));
  CHECK_THROWS_WITH(check_nesting_depth(list, "big.json", TextFormat::kJson),
                    Catch::Contains("big.json:1"));
  CHECK_NOTHROW(check_nesting_depth(list.substr(0, list.size() / 2) + "]", "half.json",
                                    TextFormat::kJson));
}

TEST_CASE("XML nesting: elements, not comments, declarations or self-closing tags") {
  CHECK_NOTHROW(check_nesting_depth(xml(64), "r.urdf", TextFormat::kXml));
  CHECK_THROWS_WITH(check_nesting_depth("<?xml version=\"1.0\"?>\n" + xml(65), "r.urdf",
                                        TextFormat::kXml),
                    Catch::Contains("r.urdf:2") && Catch::Contains("XML nests deeper than 64"));
  std::string flat = "<?xml version=\"1.0\"?>\n<!DOCTYPE robot>\n<robot>\n";
  for (int i = 0; i < 1000; ++i)
    flat += "<!-- <a> --><link name=\"a>b\"/><![CDATA[<a><a>]]><b x='>'></b>\n";
  flat += "</robot>\n";
  CHECK_NOTHROW(check_nesting_depth(flat, "flat.urdf", TextFormat::kXml));
}

TEST_CASE("JSON nesting: brackets outside strings") {
  std::string j = "{\"a\": \"" + std::string(500, '[') + "\", \"b\": " +
                  std::string(63, '[') + std::string(63, ']') + "}";
  CHECK_NOTHROW(check_nesting_depth(j, "r.json", TextFormat::kJson));
  CHECK_THROWS_AS(check_nesting_depth(std::string(65, '[') + std::string(65, ']'), "r.json",
                                      TextFormat::kJson),
                  InputError);
}

TEST_CASE("read_structured_file refuses large files and folders by name") {
  const fs::path dir = fs::temp_directory_path() / "pmcal_test_input_limits";
  fs::create_directories(dir);
  const fs::path big = dir / "big.yaml";
  { std::ofstream(big) << "a: 1\n"; }
  fs::resize_file(big, pmcal::kMaxStructuredFileBytes + 1);  // sparse: no disk used
  CHECK_THROWS_WITH(pmcal::read_structured_file(big, TextFormat::kYaml, "scene file"),
                    Catch::Contains("scene file") && Catch::Contains("big.yaml") &&
                        Catch::Contains("64 MB"));
  CHECK_THROWS_WITH(pmcal::read_structured_file(dir, TextFormat::kYaml, "scene file"),
                    Catch::Contains("folder"));
  fs::resize_file(big, 5);
  CHECK(pmcal::read_structured_file(big, TextFormat::kYaml, "scene file") == "a: 1\n");
  fs::remove_all(dir);
}

TEST_CASE("every YAML file pmcal ships passes the checks") {
  // The repository's own files: what the scan must not refuse.
  const fs::path root = fs::path(PMCAL_TEST_DATA_DIR).parent_path().parent_path();
  int files = 0;
  for (const char* folder : {"mechanisms", "examples", "tests/data"}) {
    if (!fs::is_directory(root / folder)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root / folder)) {
      if (entry.path().extension() != ".yaml") continue;
      const std::string text = pmcal::read_text_file(entry.path());
      if (text.starts_with("%YAML:1.0")) {  // OpenCV's dialect: the scan only
        CHECK_NOTHROW(check_nesting_depth(text, entry.path().string(), TextFormat::kYaml));
      } else {
        INFO(entry.path());
        CHECK_NOTHROW(pmcal::load_yaml_file(entry.path(), "file"));
      }
      ++files;
    }
  }
  CHECK(files >= 5);
}
