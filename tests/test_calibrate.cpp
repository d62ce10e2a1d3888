// `pmcal calibrate` on simulated datasets written to disk: every method end to
// end, the files it writes, and the errors it gives before any long work.
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "i4_scenario.hpp"
#include "pmcal/identification/calibrate.hpp"
#include "pmcal/identification/dataset.hpp"
#include "pmcal/core/io.hpp"
#include "legs_four_step.hpp"
#include "cli_helpers.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using namespace pmcal;

namespace {

const i4::I4Model kModel;
const NoiseLevels kNoise{1e-4, 5e-4, 1e-3, 1e-3};

/// A noisy I4 session: base sets, 20 identification poses, 20 validation poses.
std::vector<Sample> session(std::uint64_t seed) {
  std::vector<Sample> samples = testing::i4_session(kModel, testing::i4_truth(), 20, seed, kNoise);
  std::mt19937_64 rng(seed + 100);
  const Eigen::VectorXd xi = testing::i4_truth().values();
  for (const auto& X : sample_workspace(kModel, testing::i4_truth(), 20, rng))
    samples.push_back(observe(kModel, xi, testing::i4_setup(), kModel.ikm(xi, X), "validation", kNoise));
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k].image = fmt::format("img{:03}", k);
  for (Sample& s : samples) add_noise(s, kNoise, rng);
  return samples;
}

fs::path write_session(const std::string& name, const std::vector<Sample>& samples) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("pmcal_test_calibrate_{}_{}", ::getpid(), name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  Dataset data;
  data.mechanism = "i4";
  data.samples = samples;
  write_dataset(data, dir, kModel.nominal());
  return dir;
}

int run(const std::string& args, std::string* err = nullptr) {
  static const fs::path dir = testing::scratch_dir("calibrate_cli");
  const testing::Run r = testing::run_pmcal_in(dir, args);
  if (err) *err = r.err;
  return r.exit_code;
}

}  // namespace

TEST_CASE("calibrate: every method brings the paper's combinations close to the truth", "[calibrate]") {
  const std::vector<Sample> samples = session(11);
  const Eigen::Vector4d truth = testing::i4_combinations(testing::i4_truth());
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  for (const std::string method : {"jacobian", "ikm", "legs", "joint", "ikm+jacobian"}) {
    INFO("method " << method);
    const CalibrationReport r = calibrate(kModel, kModel.nominal(), samples, load_terms(loader, method));
    const Eigen::Vector4d found = testing::i4_combinations(r.identification.geometry);
    // Within 5 standard deviations of the truth, with the deviation the method reports.
    for (const auto& c : r.identification.combinations) {
      double true_value = 0;
      for (const auto& [name, coefficient] : c.combination.terms) true_value += coefficient * testing::i4_truth().value(name);
      CHECK(std::abs(c.value - true_value) < 5 * c.sd + 1e-9);
    }
    CHECK((found - truth).cwiseAbs().maxCoeff() < 2e-3);
    // The a priori set is worse than the identified one on held-out poses.
    CHECK(r.gaps_identified.stats.rms < r.gaps_nominal.stats.rms);
    CHECK(r.validation_set == "validation");
    REQUIRE(r.prediction_identified.has_value());
    CHECK(r.prediction_identified->stats.rms < r.prediction_nominal->stats.rms);
    CHECK(r.identification.at_bounds.empty());
  }
}

TEST_CASE("calibrate: images that miss rods, the first one all of them, still calibrate", "[calibrate]") {
  std::vector<Sample> samples = session(12);
  const Eigen::Vector4d truth = testing::i4_combinations(testing::i4_truth());
  bool first = true;
  int k = 0;
  for (Sample& s : samples) {
    if (s.set != "identification") continue;
    if (first) {
      s.rods.clear();  // the first identification image sees no rod at all
      first = false;
      continue;
    }
    // Every other image misses one rod, a different one each time.
    s.rods.erase(s.rods.begin() + (k++ % static_cast<int>(s.rods.size())));
  }
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  for (const std::string method : {"legs", "joint"}) {
    INFO("method " << method);
    const CalibrationReport r = calibrate(kModel, kModel.nominal(), samples, load_terms(loader, method));
    CHECK((testing::i4_combinations(r.identification.geometry) - truth).cwiseAbs().maxCoeff() < 2e-3);
  }
}

TEST_CASE("pmcal calibrate writes the result and the calibrated geometry", "[calibrate][cli]") {
  const fs::path dir = write_session("ok", session(12));
  const fs::path out = dir / "out";
  fs::create_directories(out);
  std::string err;
  REQUIRE(run(fmt::format("calibrate '{}' --method joint --robust huber:3 -o '{}'", dir.string(), (out / "result.yaml").string()), &err) == 0);
  const std::string result = read_text_file(out / "result.yaml");
  CHECK_THAT(result, Catch::Contains("method: ikm+legs") && Catch::Contains("combinations:") &&
                         Catch::Contains("observability:") && Catch::Contains("validation:"));
  ParameterSet calibrated = kModel.nominal();
  calibrated.load_yaml(out / "result-geometry.yaml");
  const Eigen::Vector4d error = testing::i4_combinations(calibrated) - testing::i4_combinations(testing::i4_truth());
  CHECK(error.cwiseAbs().maxCoeff() < 2e-3);
  fs::remove_all(dir);
}

TEST_CASE("pmcal calibrate warns of a variance factor far from 1 and scales the sd on request",
          "[calibrate][cli]") {
  // Board poses 3 times noisier than their stated sd: the IKM's variance factor near 9.
  std::vector<Sample> samples = session(14);
  std::mt19937_64 rng(14);
  for (Sample& s : samples) {
    const Eigen::Matrix<double, 6, 1> sigma = s.board->sigma;
    add_noise(s, NoiseLevels{2 * kNoise.board_position, 2 * kNoise.board_angle, 0, 0}, rng);
    s.board->sigma = sigma;
  }
  const fs::path dir = write_session("variance", samples);
  const fs::path a = dir / "a.yaml", b = dir / "b.yaml";
  const testing::Run plain = testing::run_pmcal_in(dir, fmt::format("calibrate '{}' --method ikm -o '{}'", dir.string(), a.string()));
  REQUIRE(plain.exit_code == 0);
  CHECK_THAT(plain.out, Catch::Contains("warning: variance factor") && Catch::Contains("'ikm'") &&
                            Catch::Contains("not scaled (ask for it: --scale-sd)"));
  CHECK_THAT(read_text_file(a), Catch::Contains("sd_scaled_by_variance_factor: false") &&
                                    Catch::Contains("warnings:\n  - \"variance factor"));
  REQUIRE(run(fmt::format("calibrate '{}' --method ikm --scale-sd -o '{}'", dir.string(), b.string())) == 0);
  CHECK_THAT(read_text_file(b), Catch::Contains("sd_scaled_by_variance_factor: true"));
  fs::remove_all(dir);
}

TEST_CASE("pmcal calibrate refuses a pose set that loses a combination, and writes nothing", "[calibrate][cli]") {
  std::vector<Sample> samples = session(13);
  const Sample* first = nullptr;
  for (Sample& s : samples) {
    if (s.set != sets::kIdentification) continue;
    if (!first) first = &s;
    else {  // every identification image the same pose
      const std::string image = s.image;
      s = *first;
      s.image = image;
    }
  }
  const fs::path dir = write_session("degenerate", samples);
  std::string err;
  CHECK(run(fmt::format("calibrate '{}' --method jacobian -o '{}'", dir.string(), (dir / "result.yaml").string()), &err) != 0);
  CHECK_THAT(err, Catch::Contains("loses"));
  CHECK_FALSE(fs::exists(dir / "result.yaml"));
  CHECK_FALSE(fs::exists(dir / "result-geometry.yaml"));
  CHECK(run(fmt::format("calibrate '{}' --method nosuch", dir.string()), &err) != 0);
  CHECK_THAT(err, Catch::Contains("no identifier plugin named 'nosuch'") && Catch::Contains("jacobian"));
  CHECK(run(fmt::format("calibrate '{}' --robust tukey:1", dir.string()), &err) != 0);
  CHECK_THAT(err, Catch::Contains("huber:SCALE or cauchy:SCALE"));
  CHECK(run("calibrate /no/such/dataset", &err) != 0);
  CHECK_THAT(err, Catch::Contains("/no/such/dataset"));
  fs::remove_all(dir);
}

TEST_CASE("pmcal calibrate takes the nominal geometry from a URDF and writes the calibrated URDF",
          "[calibrate][cli][urdf]") {
  const fs::path dir = write_session("urdf", session(14));
  std::string err;
  REQUIRE(run(fmt::format("urdf export i4 -o '{}'", (dir / "nominal.urdf").string()), &err) == 0);
  REQUIRE(run(fmt::format("calibrate '{}' --method ikm --geometry '{}' -o '{}'", dir.string(),
                          (dir / "nominal.urdf").string(), (dir / "result.yaml").string()), &err) == 0);
  REQUIRE(fs::exists(dir / "result.urdf"));
  REQUIRE(run(fmt::format("urdf import '{}' -o '{}'", (dir / "result.urdf").string(), (dir / "back.yaml").string()), &err) == 0);
  ParameterSet from_urdf = kModel.nominal(), from_yaml = kModel.nominal();
  from_urdf.load_yaml(dir / "back.yaml");
  from_yaml.load_yaml(dir / "result-geometry.yaml");
  CHECK((from_urdf.values() - from_yaml.values()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((from_yaml.values() - kModel.nominal().values()).cwiseAbs().maxCoeff() > 1e-4);  // it moved
  fs::remove_all(dir);
}

TEST_CASE("pmcal calibrate --method legs4 runs the paper's four-step legs procedure", "[calibrate][cli]") {
  std::vector<Sample> samples = session(15);
  const Eigen::VectorXd xi = testing::i4_truth().values();
  Eigen::VectorXd centre(4);
  centre << 0.75, 0.0, -0.6, 0.0;
  std::mt19937_64 rng(16);
  for (int a = 0; a < 4; ++a)
    for (double offset : {-0.15, 0.15})
      for (const Eigen::VectorXd& q : locked_actuator_set(kModel, testing::i4_truth(), centre, a, offset, 10)) {
        Sample s = observe(kModel, xi, testing::i4_setup(), q, locked_set_name(a + 1), kNoise);
        add_noise(s, kNoise, rng);
        s.image = fmt::format("locked{}_{}", a, samples.size());
        samples.push_back(s);
      }
  const fs::path dir = write_session("legs4", samples);
  std::string err;
  REQUIRE(run(fmt::format("calibrate '{}' --method legs4 -o '{}'", dir.string(), (dir / "result.yaml").string()), &err) == 0);
  const std::string result = read_text_file(dir / "result.yaml");
  CHECK_THAT(result, Catch::Contains("method: legs4") && Catch::Contains("validation:"));
  // A method without covariance says so, and gives no sd.
  CHECK_THAT(result, Catch::Contains("covariance: none") && Catch::Contains("diagnostics: {joint_rms_m: "));
  CHECK_THAT(result, !Catch::Contains("sd:"));
  ParameterSet found = kModel.nominal();
  found.load_yaml(dir / "result-geometry.yaml");
  // Millimetre-level, as measured on this noise (docs/identification.md).
  CHECK((testing::i4_combinations(found) - testing::i4_combinations(testing::i4_truth())).cwiseAbs().maxCoeff() < 5e-3);
  fs::remove_all(dir);
}

TEST_CASE("pmcal calibrate carries the nominal strokes into the calibrated geometry, and refuses "
          "joint values outside them",
          "[calibrate][cli][strokes]") {
  const std::vector<Sample> samples = session(17);
  const fs::path dir = write_session("strokes", samples);
  // Strokes just around every recorded joint value, with digits no short decimal has.
  Eigen::VectorXd lo = samples.front().q, hi = samples.front().q;
  for (const Sample& s : samples) {
    lo = lo.cwiseMin(s.q);
    hi = hi.cwiseMax(s.q);
  }
  ParameterSet nominal = kModel.nominal();
  nominal.set_strokes({lo.array() - 1e-3 / 3, hi.array() + 1e-3 / 7});
  nominal.save_yaml(dir / "strokes.yaml");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  std::string err;
  REQUIRE(run(fmt::format("calibrate '{}' --method ikm --geometry '{}' -o '{}'", dir.string(),
                          (dir / "strokes.yaml").string(), (out / "result.yaml").string()),
              &err) == 0);
  ParameterSet calibrated = kModel.nominal();
  calibrated.load_yaml(out / "result-geometry.yaml");
  CHECK(calibrated.strokes().lower == nominal.strokes().lower);
  CHECK(calibrated.strokes().upper == nominal.strokes().upper);
  CHECK(calibrated.values() != nominal.values());  // the parameters were identified

  // A stroke that leaves out the largest q2 of the dataset: refused before any work.
  std::size_t widest = 0;
  for (std::size_t k = 0; k < samples.size(); ++k)
    if (samples[k].q[1] == hi[1]) widest = k;
  ParameterSet narrow = nominal;
  pmcal::Strokes strokes = nominal.strokes();
  strokes.upper[1] = hi[1] - 1e-6;
  narrow.set_strokes(strokes);
  narrow.save_yaml(dir / "narrow.yaml");
  CHECK(run(fmt::format("calibrate '{}' --method ikm --geometry '{}' -o '{}'", dir.string(),
                        (dir / "narrow.yaml").string(), (out / "narrow.yaml").string()),
            &err) == 1);
  CHECK_THAT(err, Catch::Contains("joints.csv") && Catch::Contains(fmt::format("image '{}'", samples[widest].image)) &&
                      Catch::Contains("q2 = ") && Catch::Contains("narrow.yaml"));
  CHECK_FALSE(fs::exists(out / "narrow.yaml"));
  fs::remove_all(dir);
}
