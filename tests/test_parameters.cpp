// Geometry files: round trip, subsets, flags, and every malformed-file error.
#include <cmath>
#include <filesystem>
#include <limits>

#include <unistd.h>

#include "gough_kernel.hpp"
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

TEST_CASE("Strokes default to the kernel's and survive a YAML round trip bit for bit", "[parameters][strokes]") {
  // gough: legs 0.75 m to 1.05 m (docs/mechanisms/gough.md), so q in [0, 0.3] m.
  ParameterSet gough = pmcal::gough::GoughModel().nominal();
  REQUIRE(gough.num_actuators() == 6);
  CHECK((gough.strokes().lower.array() == 0.0).all());
  CHECK((gough.strokes().upper.array() == 0.3).all());
  pmcal::Strokes narrow = gough.strokes();
  for (int i = 0; i < 6; ++i) {
    narrow.lower[i] = 0.01 * i + 1.0 / 3.0 * 1e-3;  // no short decimal form
    narrow.upper[i] = 0.3 - 0.1 / 7;
  }
  narrow.lower[5] = -std::numeric_limits<double>::infinity();  // no limit below
  gough.set_strokes(narrow);
  const std::string yaml = gough.to_yaml();
  CHECK_THAT(yaml, Catch::Contains("q6: [~, "));
  ParameterSet read = pmcal::gough::GoughModel().nominal();
  read.update_from_yaml(yaml, "round-trip");
  CHECK(read.strokes().lower == narrow.lower);
  CHECK(read.strokes().upper == narrow.upper);
  CHECK(read.values() == gough.values());

  // "No limit" on every side survives too: a file without `strokes:` would give back the
  // kernel's default [0, 0.3].
  pmcal::Strokes none = gough.strokes();
  none.lower.setConstant(-std::numeric_limits<double>::infinity());
  none.upper.setConstant(std::numeric_limits<double>::infinity());
  gough.set_strokes(none);
  ParameterSet unlimited = pmcal::gough::GoughModel().nominal();
  unlimited.update_from_yaml(gough.to_yaml(), "unlimited round trip");
  CHECK(unlimited.strokes().lower.array().isInf().all());
  CHECK(unlimited.strokes().upper.array().isInf().all());

  // The I4 declares no stroke: written as ~, unlimited read back.
  ParameterSet i4 = i4_nominal();
  CHECK_THAT(i4.to_yaml(), Catch::Contains("q4: [~, ~]"));
  CHECK(i4.strokes().lower.size() == 4);
  CHECK(i4.strokes().lower.array().isInf().all());
  i4.update_from_yaml("mechanism: i4\nstrokes: {q1: [-0.5, 0.5], q2: [~, 0.5], q3: [0, ~], q4: [~, ~]}\n",
                      "i4.yaml");
  CHECK(i4.strokes().lower[0] == -0.5);
  CHECK(i4.strokes().upper[1] == 0.5);
  CHECK(std::isinf(i4.strokes().lower[1]));
  CHECK(std::isinf(i4.strokes().upper[2]));
  ParameterSet back = i4_nominal();
  back.update_from_yaml(i4.to_yaml(), "i4 round trip");
  CHECK(back.strokes().lower == i4.strokes().lower);
  CHECK(back.strokes().upper == i4.strokes().upper);
}

TEST_CASE("Bad strokes are refused naming the file and the field", "[parameters][strokes]") {
  ParameterSet geometry = pmcal::gough::GoughModel().nominal();
  const pmcal::Strokes before = geometry.strokes();
  const std::string five = "q1: [0, 0.3], q2: [0, 0.3], q3: [0, 0.3], q4: [0, 0.3], q5: [0, 0.3]";
  const auto fails = [&](const std::string& strokes, const std::string& expected) {
    const std::string yaml = "mechanism: gough\nparameters: {l0_1: 0.8}\nstrokes: {" + strokes + "}\n";
    CHECK_THROWS_WITH(geometry.update_from_yaml(yaml, "g.yaml"),
                      Catch::Contains("g.yaml:3") && Catch::Contains(expected));
    CHECK(geometry.strokes().lower == before.lower);  // nothing half-applied
    CHECK(geometry.strokes().upper == before.upper);
    CHECK(geometry.value("l0_1") == 0.75);
  };
  fails(five + ", q6: [.nan, 0.3]", "'strokes.q6' must hold finite numbers (or ~ for no limit), got '.nan'");
  fails(five + ", q6: [0, .inf]", "'strokes.q6' must hold finite numbers");
  fails(five + ", q6: [0, wide]", "got 'wide'");
  fails(five + ", q6: [0.3, 0.1]", "'strokes.q6' is [0.3, 0.1]: lower must be below upper");
  fails(five + ", q6: [0.2, 0.2]", "lower must be below upper");
  fails(five + ", q6: [0.1]", "'strokes.q6' must be [lower, upper]");
  fails(five, "'strokes' gives 5 of the 6 actuators of 'gough'; missing: q6");
  fails(five + ", q6: [0, 0.3], q7: [0, 0.3]", "no actuator 'q7'; its actuators are q1 to q6");
  fails(five + ", x1: [0, 0.3]", "no actuator 'x1'");
  fails(five + ", q06: [0, 0.3]", "no actuator 'q06'");
  CHECK_THROWS_WITH(geometry.update_from_yaml("mechanism: gough\nstrokes: [0, 0.3]\n", "g.yaml"),
                    Catch::Contains("g.yaml:2") && Catch::Contains("'strokes' must be a map"));

  // The same checks guard set_strokes.
  pmcal::Strokes bad = before;
  bad.upper[2] = std::nan("");
  CHECK_THROWS_WITH(geometry.set_strokes(bad, "api"), Catch::Contains("api: the stroke of q3"));
  bad = before;
  bad.lower.resize(5);
  CHECK_THROWS_AS(geometry.set_strokes(bad), InputError);
}
