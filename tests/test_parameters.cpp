// Geometry files: round trip, subsets, flags, and every malformed-file error.
#include <filesystem>

#include <unistd.h>

#include "i4_kernel.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/core/parameters.hpp"
#include "pmcal_catch.hpp"

using pmcal::InputError;
using pmcal::ParameterSet;

namespace {
ParameterSet i4_nominal() { return pmcal::i4::I4Model().nominal(); }
}  // namespace

TEST_CASE("A geometry survives a YAML round trip bit for bit", "[parameters]") {
  ParameterSet geometry = i4_nominal();
  geometry.set("L", 1.0 / 3.0);     // no short decimal form
  geometry.set("H", 0.1 + 0.2);     // 0.30000000000000004
  geometry.set_fixed("S", true);
  ParameterSet read = i4_nominal();
  read.update_from_yaml(geometry.to_yaml(), "round-trip");
  CHECK(read.values() == geometry.values());
  CHECK(read.free_indices() == geometry.free_indices());
}

TEST_CASE("A geometry file may list a subset of the parameters", "[parameters]") {
  ParameterSet geometry = i4_nominal();
  geometry.update_from_yaml("mechanism: i4\nparameters:\n  L: 0.995\n  q02: 1.42\n", "subset.yaml");
  CHECK(geometry.value("L") == 0.995);
  CHECK(geometry.value("q02") == 1.42);
  CHECK(geometry.value("H") == 0.400);  // untouched: the nominal
  CHECK(geometry.values().size() == 10);
}

TEST_CASE("fixed replaces the default flags and free frees", "[parameters]") {
  ParameterSet geometry = i4_nominal();
  CHECK(geometry.fixed(geometry.index("r_pinion")));
  geometry.update_from_yaml("mechanism: i4\nfixed: [L, H]\n", "flags.yaml");
  CHECK(geometry.fixed(geometry.index("L")));
  CHECK_FALSE(geometry.fixed(geometry.index("r_pinion")));
  geometry.update_from_yaml("mechanism: i4\nfree: [L]\n", "flags.yaml");
  CHECK_FALSE(geometry.fixed(geometry.index("L")));
  CHECK(geometry.fixed(geometry.index("H")));
}

TEST_CASE("Malformed geometry files name the file, the line and the field", "[parameters]") {
  ParameterSet geometry = i4_nominal();
  const Eigen::VectorXd before = geometry.values();
  const auto fails = [&](const std::string& yaml, const std::string& expected) {
    CHECK_THROWS_WITH(geometry.update_from_yaml(yaml, "g.yaml"),
                      Catch::Contains("g.yaml") && Catch::Contains(expected));
    CHECK(geometry.values() == before);  // nothing half-applied
  };
  fails("mechanism: i4\nparameters:\n  L: 1.0\n  Q: 2\n", "no parameter 'Q'");
  fails("mechanism: i4\nparameters:\n  L: 1.0\n  Q: 2\n", "g.yaml:4");
  fails("mechanism: i4\nparameters:\n  L: [1.0\n", "not valid YAML");
  fails("mechanism: gough\nparameters: {}\n", "for mechanism 'gough', expected 'i4'");
  fails("parameters:\n  L: 1.0\n", "missing field 'mechanism'");
  fails("mechanism: i4\nparameters:\n  L: one\n", "must be a finite number, got 'one'");
  fails("mechanism: i4\nparameters:\n  L: .nan\n", "must be a finite number");
  fails("mechanism: i4\nparameter:\n  L: 1.0\n", "unknown field 'parameter'");
  fails("mechanism: i4\nparameters: [1, 2]\n", "must be a map");
  fails("- a\n- b\n", "is a map");
  fails("mechanism: i4\nfixed: L\n", "must be a list");
}

TEST_CASE("save_yaml writes atomically and load_yaml reads it back", "[parameters]") {
  const auto dir = std::filesystem::temp_directory_path() / ("pmcal_test_parameters_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ParameterSet geometry = i4_nominal();
  geometry.set("D", 0.05);
  geometry.save_yaml(dir / "g.yaml");
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++files;
  CHECK(files == 1);  // no temporary left behind
  ParameterSet read = i4_nominal();
  read.load_yaml(dir / "g.yaml");
  CHECK(read.value("D") == 0.05);
  CHECK_THROWS_AS(read.load_yaml(dir / "missing.yaml"), InputError);
  CHECK_THROWS_WITH(geometry.save_yaml(dir / "no_such_dir" / "g.yaml"), Catch::Contains("cannot write"));
  std::filesystem::remove_all(dir);
}
