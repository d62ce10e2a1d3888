// The `pmcal` command as a user runs it: outputs, exit codes, and bad input.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "pmcal/core/csv.hpp"
#include "pmcal/core/io.hpp"
#include "cli_helpers.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;

namespace {

using pmcal::testing::Run;

fs::path scratch() {
  static const fs::path dir = pmcal::testing::scratch_dir("cli");
  return dir;
}

fs::path write(const std::string& name, const std::string& content) {
  return pmcal::testing::write_file(scratch(), name, content);
}

Run run_pmcal(const std::string& args) { return pmcal::testing::run_pmcal_in(scratch(), args); }

}  // namespace

TEST_CASE("pmcal plugins lists the built-in mechanisms", "[cli]") {
  const Run table = run_pmcal("plugins");
  CHECK(table.exit_code == 0);
  for (const char* name : {"i4", "gough", "h4"}) CHECK_THAT(table.out, Catch::Contains(name));
  const Run json = run_pmcal("plugins --json");
  CHECK(json.exit_code == 0);
  CHECK_THAT(json.out, Catch::Contains(R"("kind": "mechanism")") && Catch::Contains(R"("name": "gough")"));
}

TEST_CASE("pmcal eval: ikm then dkm gives the poses back to round-trip digits", "[cli]") {
  const fs::path poses = write("poses.csv", "X,Y,Z,T\n0.75,0,-0.6,0\n0.6,0.1,-0.5,0.03\n0.9,-0.15,-0.7,-0.05\n");
  const Run ikm = run_pmcal(fmt::format("eval i4 ikm --input '{}'", poses.string()));
  REQUIRE(ikm.exit_code == 0);
  const fs::path joints = write("joints.csv", ikm.out);
  const Run dkm = run_pmcal(fmt::format("eval i4 dkm --input '{}'", joints.string()));
  REQUIRE(dkm.exit_code == 0);
  const pmcal::CsvTable in = pmcal::CsvTable::read(poses);
  const pmcal::CsvTable back = pmcal::CsvTable::parse(dkm.out, "dkm output");
  CHECK(back.header() == in.header());
  REQUIRE(back.rows() == 3);
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t c = 0; c < 4; ++c) CHECK(back.number(r, c) == Approx(in.number(r, c)).margin(1e-12));
}

TEST_CASE("pmcal eval jacobian prints J11..Jnm and honours --geometry", "[cli]") {
  const fs::path poses = write("pose.csv", "X,Y,Z,T\n0.75,0,-0.6,0\n");
  const fs::path geometry = write("g.yaml", "mechanism: i4\nparameters:\n  L: 0.95\n");
  const Run nominal = run_pmcal(fmt::format("eval i4 jacobian --input '{}'", poses.string()));
  const Run moved = run_pmcal(fmt::format("eval i4 jacobian --input '{}' --geometry '{}'", poses.string(), geometry.string()));
  REQUIRE(nominal.exit_code == 0);
  REQUIRE(moved.exit_code == 0);
  const auto table = pmcal::CsvTable::parse(moved.out, "jacobian");
  CHECK(table.header().size() == 16);
  CHECK(table.header().front() == "J11");
  CHECK(table.header().back() == "J44");
  // Eq. (4) by hand at Y = 0, Z = -0.6, L = 0.95: row 1 is (1, (H - D)/rho, Z/rho, 1).
  const double hd = 0.4 - 0.0536, rho = std::sqrt(0.95 * 0.95 - hd * hd - 0.36);
  CHECK(table.number(0, table.column("J12")) == Approx(hd / rho).epsilon(1e-12));
  CHECK(table.number(0, table.column("J13")) == Approx(-0.6 / rho).epsilon(1e-12));
  CHECK(nominal.out != moved.out);
}

TEST_CASE("pmcal eval rejects bad input with a named reason and prints nothing", "[cli]") {
  const auto rejects = [](const std::string& args, const std::string& reason) {
    const Run run = run_pmcal(args);
    CHECK(run.exit_code != 0);
    CHECK(run.out.empty());
    CHECK_THAT(run.err, Catch::Contains(reason));
  };
  const std::string good_row = "0.75,0,-0.6,0\n";
  const auto input = [&](const std::string& name, const std::string& content) {
    return fmt::format("eval i4 ikm --input '{}'", write(name, content).string());
  };
  rejects(input("far.csv", "X,Y,Z,T\n" + good_row + "0.75,0,-1.5,0\n"),
          "row 2 (line 3): pose (X=0.75, Y=0, Z=-1.5, T=0) is outside the workspace");
  rejects(input("nan.csv", "X,Y,Z,T\n" + good_row + "0.75,nan,-0.6,0\n"),
          "row 2 (line 3): column 'Y' is not a finite number");
  rejects(input("text.csv", "X,Y,Z,T\n0.75,zero,-0.6,0\n"), "column 'Y' is not a number: 'zero'");
  rejects(input("missing.csv", "X,Y,T\n0.75,0,0\n"), "missing column 'Z'");
  rejects(input("ragged.csv", "X,Y,Z,T\n0.75,0,-0.6\n"), "row 1 (line 2) has 3 fields, the header has 4");
  rejects(input("empty.csv", ""), "empty CSV file");
  rejects(input("dup.csv", "X,Y,Z,Z,T\n"), "names column 'Z' twice");
  rejects(fmt::format("eval i4 dkm --input '{}'", write("cross.csv", "q1,q2,q3,q4\n0,-1.5,0,-1.5\n").string()),
          "no assembly");
  rejects(fmt::format("eval gough ikm --input '{}'", write("long.csv", "x,y,z,rx,ry,rz\n0,0,1.3,0,0,0\n").string()),
          "actuator stroke");
  rejects(fmt::format("eval i4 ikm --input '{}' --geometry '{}'", write("ok.csv", "X,Y,Z,T\n" + good_row).string(),
                      write("bad.yaml", "mechanism: i4\nparameters:\n  Lx: 1\n").string()),
          "no parameter 'Lx'");
  rejects("eval nosuch ikm --input /dev/null", "no mechanism plugin named 'nosuch'");
  rejects("eval i4 fk --input /dev/null", "fk");
  rejects("eval i4 ikm --input /no/such/file.csv", "/no/such/file.csv");
}

TEST_CASE("pmcal identifiability finds the I4's four combinations and names what a poor set loses", "[cli]") {
  const fs::path poses = write("id_poses.csv", "X,Y,Z,T\n0.75,0,-0.6,0\n0.6,0.1,-0.5,0.03\n0.9,-0.15,-0.7,-0.05\n0.55,0.18,-0.45,0.07\n");
  const Run rich = run_pmcal(fmt::format("identifiability i4 --method jacobian --poses '{}' --json", poses.string()));
  REQUIRE(rich.exit_code == 0);
  CHECK_THAT(rich.out, Catch::Contains(R"("rank": 4)") && Catch::Contains(R"("H - D")") &&
                           Catch::Contains(R"("lost": [])"));
  // The end-effector method identifies the same four; leg lines identify all seven.
  const Run ikm = run_pmcal(fmt::format("identifiability i4 --method ikm --poses '{}'", poses.string()));
  CHECK_THAT(ikm.out, Catch::Contains("rank 4 of 7"));
  const Run legs = run_pmcal(fmt::format("identifiability i4 --method legs --poses '{}'", poses.string()));
  CHECK_THAT(legs.out, Catch::Contains("rank 7 of 7"));
  const fs::path same = write("id_same.csv", "X,Y,Z,T\n0.75,0,-0.6,0\n0.75,0,-0.6,0\n");
  const Run poor = run_pmcal(fmt::format("identifiability i4 --poses '{}'", same.string()));
  REQUIRE(poor.exit_code == 0);
  CHECK_THAT(poor.out, Catch::Contains("rank 3 of 7") && Catch::Contains("loses 1 combination"));
  const Run far = run_pmcal(fmt::format("identifiability i4 --poses '{}'",
                                        write("id_far.csv", "X,Y,Z,T\n0.75,0,-1.5,0\n").string()));
  CHECK(far.exit_code != 0);
  CHECK_THAT(far.err, Catch::Contains("row 1 (line 2)"));
  const Run gough = run_pmcal(fmt::format("identifiability gough --poses '{}'",
                                          write("id_g.csv", "x,y,z,rx,ry,rz\n0,0,0.85,0,0,0\n").string()));
  // One pose: six leg lines, 4 values each, less the camera pose, cannot fix 30 parameters.
  CHECK(gough.exit_code == 0);
  CHECK_THAT(gough.out, Catch::Contains("of 30 free parameters"));
  CHECK_THAT(gough.out, Catch::Contains("rank 18 of 30"));
}

TEST_CASE("pmcal eval refuses exactly the poses whose joints leave a geometry's narrower strokes",
          "[cli][strokes]") {
  // Poses of the gough box, all inside the default strokes [0, 0.3] m.
  const std::string header = "x,y,z,rx,ry,rz\n";
  const std::vector<std::string> rows = {"0,0,0.78,0,0,0",          "0.05,0,0.8,0,0,0.1",
                                         "0,-0.05,0.82,0.05,0,0",    "-0.05,0.03,0.85,0,0.05,-0.1",
                                         "0.02,0.02,0.88,0,0,0.15", "0,0,0.92,-0.1,0,0"};
  std::string all = header;
  for (const auto& r : rows) all += r + "\n";
  const Run nominal = run_pmcal(fmt::format("eval gough ikm --input '{}'", write("g_poses.csv", all).string()));
  REQUIRE(nominal.exit_code == 0);
  const pmcal::CsvTable q_default = pmcal::CsvTable::parse(nominal.out, "default ikm");
  REQUIRE(q_default.rows() == rows.size());

  const double lower = 0.05, upper = 0.16;
  std::string strokes;
  for (int i = 1; i <= 6; ++i) strokes += fmt::format("{}q{}: [{}, {}]", i > 1 ? ", " : "", i, lower, upper);
  const fs::path narrow = write("narrow.yaml", "mechanism: gough\nstrokes: {" + strokes + "}\n");
  const std::vector<std::size_t> q_columns = q_default.columns({"q1", "q2", "q3", "q4", "q5", "q6"});
  int refused = 0, accepted = 0;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    INFO(rows[r]);
    const Eigen::VectorXd q = q_default.numbers(r, q_columns);
    int first_out = 0;
    for (int i = 6; i >= 1; --i)
      if (q[i - 1] < lower || q[i - 1] > upper) first_out = i;
    const fs::path one = write(fmt::format("g_pose{}.csv", r), header + rows[r] + "\n");
    const Run run = run_pmcal(fmt::format("eval gough ikm --input '{}' --geometry '{}'", one.string(),
                                          narrow.string()));
    if (first_out > 0) {
      ++refused;
      CHECK(run.exit_code != 0);
      CHECK(run.out.empty());
      CHECK_THAT(run.err, Catch::Contains(fmt::format("q{} = ", first_out)) &&
                              Catch::Contains("outside the actuator stroke [0.05, 0.16]"));
      // Its joint values are refused by the DKM too, and accepted with the default strokes.
      std::string joints = "q1,q2,q3,q4,q5,q6\n";
      for (int i = 0; i < 6; ++i) joints += fmt::format("{}{}", i ? "," : "", q[i]);
      const fs::path jf = write(fmt::format("g_joints{}.csv", r), joints + "\n");
      CHECK(run_pmcal(fmt::format("eval gough dkm --input '{}' --geometry '{}'", jf.string(),
                                  narrow.string())).exit_code != 0);
      CHECK(run_pmcal(fmt::format("eval gough dkm --input '{}'", jf.string())).exit_code == 0);
    } else {
      ++accepted;
      REQUIRE(run.exit_code == 0);
      const pmcal::CsvTable got = pmcal::CsvTable::parse(run.out, "narrow ikm");
      CHECK(got.numbers(0, got.columns({"q1", "q2", "q3", "q4", "q5", "q6"})) == q);
    }
  }
  CHECK(refused > 0);  // both kinds of pose were tried
  CHECK(accepted > 0);
}
