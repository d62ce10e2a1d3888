// pmcal simulate and pmcal experiment: configuration errors before any work,
// deterministic campaigns (seed, threads, shards), simulated datasets that
// calibrate back to the truth, and the noise measured against the truth.
#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include <yaml-cpp/yaml.h>

#include "cli_helpers.hpp"
#include "i4_kernel.hpp"
#include "pmcal/identification/dataset.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/experiment/session.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace pmcal;

namespace {

const fs::path& scratch() {
  static const fs::path dir = testing::scratch_dir("experiment");
  return dir;
}

testing::Run run(const std::string& args) { return testing::run_pmcal_in(scratch(), args); }

/// The truth of the tests: the paper's identified combinations (Table I).
const char* kTruth = "truth:\n  parameters: {L: 0.9949, D: 0.0703, q02: 1.3886, q04: 1.3890}\n";

/// A small direct-path campaign on the built-in I4 scene.
std::string tiny_config(const std::string& extra = "") {
  return std::string("mechanism: i4\n") + kTruth +
         "pose_sets: {base_rotation: 10, base_translation: 10, identification: 16, validation: 6, "
         "line: 5, "
         "locked: 0}\n"
         "measurement: direct\n"
         "noise: {board_position: 1.0e-4, board_angle: 5.0e-4, leg_direction: 1.0e-3, leg_moment: "
         "1.0e-3}\n"
         "seed: 5\nmethods: [ikm, jacobian]\ntrials: 4\n" +
         extra;
}

json results_without_run(const fs::path& dir) {
  json r = json::parse(read_text_file(dir / "results.json"));
  r.erase("run");
  return r;
}

/// The paper's four combinations of an I4 geometry file.
Eigen::Vector4d combinations(const fs::path& geometry_file) {
  ParameterSet g = i4::I4Model().nominal();
  g.load_yaml(geometry_file);
  return {g.value("L"), g.value("H") - g.value("D"), g.value("S") - g.value("q02") / 2,
          g.value("S") - (g.value("q04") - g.value("q03")) / 2};
}

}  // namespace

TEST_CASE("pmcal experiment refuses bad configurations before any work", "[experiment][cli]") {
  struct Case {
    std::string name, config, expected;
  };
  const std::vector<Case> cases = {
      {"unknown_field", tiny_config("colour: blue\n"), "bad_unknown_field.yaml:10"},
      {"unknown_method", tiny_config() + "", ""},
      {"unknown_mechanism", "mechanism: nosuch\n",
       "bad_unknown_mechanism.yaml:1: unknown mechanism 'nosuch'"},
      {"legs4_without_locked", tiny_config(), ""},
      {"legs4_on_gough",
       "mechanism: gough\npose_sets: {identification: 10, locked: 3}\nmeasurement: direct\n"
       "noise: {leg_direction: 1.0e-3}\nmethods: [legs4, jacobian]\n",
       "method 'legs4' supports the mechanism(s) i4 only, not 'gough'"},
      {"noise_matched_direct", std::string("mechanism: i4\nmeasurement: direct\nnoise: matched\n"),
       "'noise: matched' needs 'measurement: images'"},
      {"pose_set_field",
       std::string("mechanism: i4\npose_sets: {identification: 20, circles: 3}\n"),
       "bad_pose_set_field.yaml:2: unknown field 'pose_sets.circles'"},
      {"camera_away",
       std::string("mechanism: i4\ncamera_pose: {position: [0.75, 0, -2.45], look_at: [0.75, 0, "
                   "-5.0], up: [0, -1, 0]}\n"
                   "measurement: direct\nnoise: {board_position: 1.0e-4}\n"),
       "sees none of the 8 rods"},
  };
  for (Case c : cases) {
    if (c.name == "unknown_method") {
      c.config = tiny_config();
      c.config.replace(c.config.find("[ikm, jacobian]"), 15, "[ikm, nosuch]");
      c.expected = "unknown method 'nosuch'";
    }
    if (c.name == "legs4_without_locked") {
      c.config = tiny_config();
      c.config.replace(c.config.find("[ikm, jacobian]"), 15, "[legs4, jacobian]");
      c.expected = "'legs4' needs the locked sets";
    }
    INFO(c.name);
    const fs::path file = testing::write_file(scratch(), "bad_" + c.name + ".yaml", c.config);
    const fs::path out = scratch() / ("report_" + c.name);
    const testing::Run r = run(fmt::format("experiment '{}' -o '{}'", file.string(), out.string()));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.err, Catch::Contains(c.expected));
    CHECK_FALSE(fs::exists(out));  // refused before anything was written
  }
  const testing::Run shard =
      run(fmt::format("experiment '{}' --shard 3/2 -o '{}'",
                      testing::write_file(scratch(), "ok.yaml", tiny_config()).string(),
                      (scratch() / "report_shard").string()));
  CHECK(shard.exit_code == 1);
  CHECK_THAT(shard.err, Catch::Contains("--shard '3/2'"));
}

TEST_CASE("a direct-path campaign is deterministic over threads and shards", "[experiment][cli]") {
  const fs::path file = testing::write_file(scratch(), "tiny.yaml", tiny_config());
  const fs::path a = scratch() / "a", b = scratch() / "b", s1 = scratch() / "s1",
                 s2 = scratch() / "s2", merged = scratch() / "merged";
  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --threads 1", file.string(), a.string()))
              .exit_code == 0);
  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --threads 2", file.string(), b.string()))
              .exit_code == 0);
  const json ra = results_without_run(a);
  CHECK(ra == results_without_run(b));
  REQUIRE(ra["trials"].size() == 4);
  for (const char* f :
       {"results.json", "trials.csv", "monte_carlo.csv", "ranking.csv", "report.md"})
    CHECK(fs::is_regular_file(a / f));
  // Every trial's identified combinations are close to the truth, the a priori ones are not.
  for (const auto& t : ra["trials"])
    for (const char* m : {"ikm", "jacobian"})
      for (std::size_t k = 0; k < 4; ++k) {
        const double error = t["methods"][m]["combinations"][k].get<double>() -
                             ra["combinations"][k]["true"].get<double>();
        CHECK(std::abs(error) < 6 * t["methods"][m]["sd"][k].get<double>());
      }
  CHECK(ra["summary"]["levels"][0]["methods"]["nominal"]["gap_rms"]["median"].get<double>() >
        3 * ra["summary"]["levels"][0]["methods"]["jacobian"]["gap_rms"]["median"].get<double>());

  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --shard 1/2", file.string(), s1.string()))
              .exit_code == 0);
  REQUIRE(run(fmt::format("experiment '{}' -o '{}' --shard 2/2 --threads 1", file.string(),
                          s2.string()))
              .exit_code == 0);
  CHECK(json::parse(read_text_file(s1 / "results.json"))["trials"].size() == 2);
  // An incomplete set of shards is refused.
  const testing::Run partial =
      run(fmt::format("experiment --merge '{}' -o '{}'", s1.string(), merged.string()));
  CHECK(partial.exit_code == 1);
  CHECK_THAT(partial.err, Catch::Contains("1 of 2 shards"));
  REQUIRE(run(fmt::format("experiment --merge '{}' '{}' -o '{}'", s2.string(), s1.string(),
                          merged.string()))
              .exit_code == 0);
  CHECK(results_without_run(merged) == ra);
  // Another seed is another campaign, and shards of different campaigns do not merge.
  const fs::path c = scratch() / "c";
  REQUIRE(
      run(fmt::format("experiment '{}' -o '{}' --seed 6 --shard 2/2", file.string(), c.string()))
          .exit_code == 0);
  const testing::Run mixed = run(fmt::format("experiment --merge '{}' '{}' -o '{}'", s1.string(),
                                             c.string(), (scratch() / "mixed").string()));
  CHECK(mixed.exit_code == 1);
  CHECK_THAT(mixed.err, Catch::Contains("not a shard of the same campaign"));
}

TEST_CASE("pmcal simulate (direct) then pmcal calibrate recovers the truth",
          "[experiment][cli][simulate]") {
  const std::string base =
      std::string("mechanism: i4\n") + kTruth +
      "pose_sets: {base_rotation: 20, base_translation: 20, identification: 20, validation: 6, "
      "line: 0, locked: 3}\nmeasurement: direct\nseed: 9\n";
  // Zero noise: the truth comes back to rounding, for every method.
  const fs::path exact_scene = testing::write_file(scratch(), "exact.yaml", base);
  const fs::path exact = scratch() / "exact_dataset";
  testing::Run r = run(fmt::format("simulate '{}' -o '{}'", exact_scene.string(), exact.string()));
  REQUIRE(r.exit_code == 0);
  for (const char* f :
       {"dataset.yaml", "joints.csv", "board_poses.csv", "leg_lines.csv", "camera.yaml",
        "truth/geometry.yaml", "truth/setup.yaml", "truth/board_poses.csv"})
    CHECK(fs::is_regular_file(exact / f));
  const Eigen::Vector4d expected = combinations(exact / "truth" / "geometry.yaml");
  CHECK(std::abs(expected[0] - 0.9949) < 1e-15);
  for (const char* method : {"jacobian", "ikm", "legs", "legs4"}) {
    INFO(method);
    const fs::path out = exact / fmt::format("{}.yaml", method);
    r = run(
        fmt::format("calibrate '{}' --method {} -o '{}'", exact.string(), method, out.string()));
    REQUIRE(r.exit_code == 0);
    const Eigen::Vector4d found = combinations(exact / fmt::format("{}-geometry.yaml", method));
    CHECK((found - expected).cwiseAbs().maxCoeff() < 1e-6);
  }

  // With noise: the errors are within a few of the reported standard deviations.
  const fs::path noisy_scene =
      testing::write_file(scratch(), "noisy.yaml",
                          base +
                              "noise: {board_position: 1.0e-4, board_angle: 5.0e-4, leg_direction: "
                              "1.0e-3, leg_moment: 1.0e-3}\n");
  const fs::path noisy = scratch() / "noisy_dataset";
  REQUIRE(
      run(fmt::format("simulate '{}' -o '{}'", noisy_scene.string(), noisy.string())).exit_code ==
      0);
  for (const char* method : {"jacobian", "ikm", "joint"}) {
    INFO(method);
    const fs::path out = noisy / fmt::format("{}.yaml", method);
    REQUIRE(
        run(fmt::format("calibrate '{}' --method {} -o '{}'", noisy.string(), method, out.string()))
            .exit_code == 0);
    const YAML::Node result = YAML::LoadFile(out.string());
    const Eigen::Vector4d found = combinations(noisy / fmt::format("{}-geometry.yaml", method));
    // The result lists the base parameters' sd; a loose bound on the combinations:
    // 5 times the largest sd, times the 2 parameters a combination sums (S - q02/2 ...).
    double largest_sd = 0;
    for (const auto& kv : result["identified"])
      largest_sd = std::max(largest_sd, kv.second["sd"].as<double>());
    CHECK(largest_sd > 0);
    CHECK((found - expected).cwiseAbs().maxCoeff() < 10 * largest_sd);
    CHECK((found - expected).cwiseAbs().maxCoeff() > 1e-7);  // the noise was there
  }

  // A dataset with a missing file is refused, naming it.
  fs::remove(noisy / "joints.csv");
  r = run(fmt::format("calibrate '{}' -o '{}'", noisy.string(), (noisy / "x.yaml").string()));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("joints.csv"));
}

TEST_CASE("measure_noise recovers the levels of direct observations", "[experiment]") {
  SessionSpec spec;
  spec.model = std::make_shared<i4::I4Model>();
  spec.nominal = spec.model->nominal();
  spec.truth = spec.nominal;
  spec.setup.X_CB.translation() = Eigen::Vector3d(-0.75, 0.0, 2.5);
  spec.counts = PoseCounts{0, 0, 200, 0, 0, 0};
  const std::vector<Sample> joints = session_joints(spec);
  const NoiseLevels noise{2e-4, 1e-3, 2e-3, 5e-4};
  const MeasuredNoise m = measure_noise(direct_observations(spec, joints, noise, 3),
                                        true_observations(spec, joints, NoiseLevels{}));
  CHECK(m.boards == 200);
  CHECK(m.rods == 1600);
  // 200 board and 1600 rod errors: the robust (median) levels within about 3 of their
  // standard errors (about 5% and 2.5%), the RMS ones closer still.
  CHECK(m.levels.board_position == Approx(noise.board_position).epsilon(0.15));
  CHECK(m.levels.board_angle == Approx(noise.board_angle).epsilon(0.15));
  CHECK(m.levels.leg_direction == Approx(noise.leg_direction).epsilon(0.08));
  CHECK(m.levels.leg_moment == Approx(noise.leg_moment).epsilon(0.08));
  CHECK(m.rms.board_position == Approx(noise.board_position).epsilon(0.1));
  CHECK(m.rms.leg_direction == Approx(noise.leg_direction).epsilon(0.06));
  CHECK(m.board_outliers == 0);
}

TEST_CASE("truth.tolerances.free draws every free parameter and leaves the fixed ones", "[experiment]") {
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  const YAML::Node doc = YAML::Load("mechanism: i4\ntruth:\n  tolerances: {free: 0.002, L: 0.0}\nseed: 4\n");
  const SessionSpec spec = parse_session(loader, doc, "inline.yaml");
  const ParameterSet nominal = i4::I4Model().nominal();
  int moved = 0;
  for (std::size_t i = 0; i < nominal.info().size(); ++i) {
    const double d = spec.truth.values()[static_cast<Eigen::Index>(i)] - nominal.values()[static_cast<Eigen::Index>(i)];
    INFO(nominal.info()[i].name);
    if (nominal.fixed(i) || nominal.info()[i].name == "L") {
      CHECK(d == 0.0);  // fixed, or named with sd 0
    } else {
      CHECK(std::abs(d) < 5 * 0.002);
      moved += d != 0.0;
    }
  }
  int free = 0;
  for (std::size_t i = 0; i < nominal.info().size(); ++i) free += !nominal.fixed(i);
  CHECK(moved == free - 1);
}

TEST_CASE("pmcal simulate draws joint values only inside the geometry's strokes",
          "[experiment][cli][simulate][strokes]") {
  const double lower = 0.1, upper = 0.2;  // inside the gough's default [0, 0.3] m
  std::string strokes;
  for (int i = 1; i <= 6; ++i) strokes += fmt::format("{}q{}: [{}, {}]", i > 1 ? ", " : "", i, lower, upper);
  testing::write_file(scratch(), "narrow_strokes.yaml", "mechanism: gough\nstrokes: {" + strokes + "}\n");
  const auto simulate = [&](const std::string& name, const std::string& geometry) {
    const fs::path scene = testing::write_file(
        scratch(), name + ".yaml",
        "mechanism: gough\n" + geometry +
            "pose_sets: {base_rotation: 0, base_translation: 0, identification: 30, validation: 10, "
            "line: 0, locked: 0}\nmeasurement: direct\nseed: 3\n");
    const fs::path out = scratch() / name;
    const testing::Run r = run(fmt::format("simulate '{}' -o '{}'", scene.string(), out.string()));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const Dataset data = read_dataset(out, 6);
    REQUIRE(data.samples.size() == 40);
    return data;
  };
  const auto outside = [&](const Dataset& data) {
    int count = 0;
    for (const Sample& s : data.samples) count += (s.q.array() < lower).any() || (s.q.array() > upper).any();
    return count;
  };
  const Dataset narrow = simulate("narrow_session", "geometry: narrow_strokes.yaml\n");
  CHECK(outside(narrow) == 0);
  // With the default strokes the same draws leave the narrow ones: the strokes did the work.
  const Dataset wide = simulate("wide_session", "");
  CHECK(outside(wide) > 0);
  for (const Sample& s : wide.samples) CHECK(((s.q.array() >= 0.0) && (s.q.array() <= 0.3)).all());
  // The simulated robot's geometry carries the strokes.
  const std::string truth_yaml = read_text_file(scratch() / "narrow_session" / "truth" / "geometry.yaml");
  CHECK_THAT(truth_yaml, Catch::Contains("q6: [0.1, 0.2]"));
}
