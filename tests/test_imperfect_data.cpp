// Every method through imperfect data (simulated I4): images where only some legs
// were measured, leg data that disagree with the boards, a noise model that does not
// fit, board poses within noise of a stroke end, and a "before calibration" figure
// that does not depend on the method.
#include <fmt/format.h>

#include <random>

#include "i4_scenario.hpp"
#include "pmcal/identification/calibrate.hpp"
#include "pmcal/identification/error_term.hpp"
#include "pmcal/identification/jacobian_method.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;

namespace {

const i4::I4Model kModel;
const NoiseLevels kNoise{1e-4, 5e-4, 1e-3, 1e-3};

const PluginLoader& loader() {
  static const PluginLoader l({PMCAL_TEST_PLUGIN_DIR}, false);
  return l;
}

/// Base sets, 20 identification and 10 validation poses of the true robot, with noise
/// `noise` (times `board_factor` on the boards: a noise model that does not fit).
std::vector<Sample> session(std::uint64_t seed, const NoiseLevels& noise = kNoise,
                            double board_factor = 1.0) {
  const Eigen::VectorXd xi = testing::i4_truth().values();
  std::vector<Sample> samples = testing::i4_session(kModel, testing::i4_truth(), 20, seed, noise);
  std::mt19937_64 rng(seed + 100);
  for (const auto& X : sample_workspace(kModel, testing::i4_truth(), 10, rng))
    samples.push_back(observe(kModel, xi, testing::i4_setup(), kModel.ikm(xi, X), "validation", noise));
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k].image = fmt::format("img{:03}", k);
  NoiseLevels drawn = noise;
  drawn.board_position *= board_factor;
  drawn.board_angle *= board_factor;
  for (Sample& s : samples) add_noise(s, drawn, rng);
  return samples;
}

double true_value(const Combination& c) {
  double v = 0;
  for (const auto& [name, coefficient] : c.terms) v += coefficient * testing::i4_truth().value(name);
  return v;
}

/// Largest |estimate - truth| / sd over the identified combinations.
double worst_sd(const Identification& id) {
  double worst = 0;
  for (const auto& c : id.combinations) worst = std::max(worst, std::abs(c.value - true_value(c.combination)) / c.sd);
  return worst;
}

/// Keeps the rods of two legs per identification image (legs k, k+1 of image k, mod 4).
void keep_two_legs(std::vector<Sample>& samples) {
  int k = 0;
  for (Sample& s : samples) {
    if (s.set != sets::kIdentification) continue;
    std::erase_if(s.rods, [&](const RodObservation& r) {
      const int leg = r.rod / 2;  // the I4's rods 2i, 2i+1 are leg i's
      return leg != k % 4 && leg != (k + 1) % 4;
    });
    ++k;
  }
}

}  // namespace

TEST_CASE("Jacobian method: images with some legs measured count leg by leg", "[imperfect][jacobian]") {
  // No identification image sees all four legs: before, "nothing to analyse".
  std::vector<Sample> exact = session(31, NoiseLevels{});
  keep_two_legs(exact);
  const auto terms = load_terms(loader(), "jacobian");
  const CalibrationReport r = calibrate(kModel, kModel.nominal(), exact, terms);
  // Eq. (4): row i of J is (1, u_iy/u_ix, u_iz/u_ix, s_i), two entries per measured leg.
  CHECK(r.identification.residuals == 20 * 2 * 2);
  // Noise-free observations: the truth, to the solver's precision.
  for (const auto& c : r.identification.combinations) CHECK(c.value == Approx(true_value(c.combination)).margin(1e-7));

  // With noise: within 3 sd of the truth, and the sd larger than with every leg measured.
  std::vector<Sample> noisy = session(32);
  const CalibrationReport full = calibrate(kModel, kModel.nominal(), noisy, terms);
  keep_two_legs(noisy);
  const CalibrationReport half = calibrate(kModel, kModel.nominal(), noisy, terms);
  CHECK(worst_sd(half.identification) < 3);
  REQUIRE(half.identification.combinations.size() == full.identification.combinations.size());
  for (std::size_t k = 0; k < half.identification.combinations.size(); ++k)
    CHECK(half.identification.combinations[k].sd > full.identification.combinations[k].sd);
}

TEST_CASE("Jacobian method: with nothing to use, the message names the legs, images and set",
          "[imperfect][jacobian]") {
  std::vector<Sample> samples = session(33);
  std::vector<const Sample*> identification;
  for (Sample& s : samples)
    if (s.set == sets::kIdentification) {
      s.rods.clear();
      identification.push_back(&s);
    }
  BaseAxes axes;
  CHECK_THROWS_MATCHES(measure_jacobians(kModel, kModel.nominal().values(), axes, identification), InputError,
                       Catch::Matchers::Message(
                           "the Jacobian method has nothing to use in the 20 image(s) of the "
                           "'identification' set: no entry of J comes from the legs each image "
                           "measured (legs not measured: leg 1 in 20, leg 2 in 20, leg 3 in 20, "
                           "leg 4 in 20)"));
}

TEST_CASE("The validation's \"before\" figure is the nominal's own, the same for every method",
          "[imperfect][validation]") {
  const std::vector<Sample> samples = session(34);
  const CalibrationReport ikm = calibrate(kModel, kModel.nominal(), samples, load_terms(loader(), "ikm"));
  const CalibrationReport legs = calibrate(kModel, kModel.nominal(), samples, load_terms(loader(), "legs"));
  // The two methods place the board differently...
  CHECK((ikm.setup.X_ET.translation() - legs.setup.X_ET.translation()).norm() > 1e-4);
  // ...but the nominal is validated with its own placement: the same figures.
  CHECK(ikm.gaps_nominal.stats.rms == Approx(legs.gaps_nominal.stats.rms).epsilon(1e-12));
  CHECK(ikm.prediction_nominal->stats.rms == Approx(legs.prediction_nominal->stats.rms).epsilon(1e-12));
  // Computed another way: the gaps with the offset fitted for the nominal.
  const Setup own = fit_setup(kModel, kModel.nominal().values(), select(samples, sets::kIdentification));
  const DisplacementGaps direct = displacement_gaps(kModel, kModel.nominal().values(), samples,
                                                    sets::kValidation, own.X_ET.translation());
  CHECK(ikm.gaps_nominal.stats.rms == Approx(direct.stats.rms).epsilon(1e-12));
}

TEST_CASE("Board poses within noise of a stroke end calibrate, joint values beyond it are refused",
          "[imperfect][strokes]") {
  std::vector<Sample> samples = session(35);
  // Strokes that end at the identification set's extreme joint values: those poses sit
  // on a stroke end, and their noisy board poses' IKM falls outside it by the noise.
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(4, 1e9), hi = -lo;
  for (const Sample& s : samples) {
    lo = lo.cwiseMin(s.q);
    hi = hi.cwiseMax(s.q);
  }
  ParameterSet nominal = kModel.nominal();
  nominal.set_strokes(Strokes{lo, hi});
  const Eigen::VectorXd xi = testing::i4_truth().values();
  const Setup truth_setup = testing::i4_setup();
  int outside = 0;
  for (const Sample* s : select(samples, sets::kIdentification)) {
    const Eigen::Isometry3d X_BE = truth_setup.X_CB.inverse() * s->board->X_CT * truth_setup.X_ET.inverse();
    const Eigen::VectorXd q = kModel.ikm(xi, kModel.pose_from_end_effector(xi, X_BE));
    const double beyond = std::max((lo - q).maxCoeff(), (q - hi).maxCoeff());
    if (beyond > 0) {
      CHECK(beyond < 1e-3);  // within the noise: 0.1 mm and 0.5 mrad on a board
      ++outside;
    }
  }
  REQUIRE(outside > 0);
  for (const std::string method : {"ikm", "joint"}) {
    INFO("method " << method);
    const CalibrationReport r = calibrate(kModel, nominal, samples, load_terms(loader(), method));
    CHECK(worst_sd(r.identification) < 3);
  }
  // An encoder value far beyond the stroke (10 mm) is a pose outside it: refused by name.
  Sample& far = samples[45];
  far.q[2] = hi[2] + 0.01;
  CHECK_THROWS_WITH(calibrate(kModel, nominal, samples, load_terms(loader(), "ikm")),
                    Catch::Contains(fmt::format("image '{}'", far.image)) && Catch::Contains("q3 = ") &&
                        Catch::Contains("outside its stroke"));
}

TEST_CASE("Joint: leg data that disagree with the boards are down-weighted, and said so",
          "[imperfect][robust]") {
  std::vector<Sample> samples = session(36);
  // Every rod tilted in depth by 20 mrad (20 of its sd): edges biased as on real images.
  for (Sample& s : samples)
    for (RodObservation& r : s.rods) {
      const Eigen::Vector3d depth = Eigen::Vector3d::UnitZ() - r.u_C.z() * r.u_C;
      r.u_C = (r.u_C + 0.02 * depth.normalized()).normalized();
      r.m_C.reset();
    }
  const auto terms = load_terms(loader(), "joint");
  IdentifyOptions plain;
  plain.consistency = false;
  const CalibrationReport pulled = calibrate(kModel, kModel.nominal(), samples, terms, plain);
  const CalibrationReport tested = calibrate(kModel, kModel.nominal(), samples, terms);
  INFO("without the test " << worst_sd(pulled.identification) << " sd, with it " << worst_sd(tested.identification));
  std::string fits;
  for (const GroupFit& g : tested.identification.groups)
    fits += fmt::format("{}: chi2 {:.1f} over {:.1f}, factor {:.2f}, weight {:.3f}; ", g.name, g.chi2,
                        g.redundancy, g.variance_factor, g.weight);
  INFO(fits);
  CHECK(worst_sd(pulled.identification) > 5);
  CHECK(worst_sd(tested.identification) < 3);
  REQUIRE(tested.identification.groups.size() == 2);
  CHECK(tested.identification.groups[0].name == "ikm");
  CHECK(tested.identification.groups[0].weight == 1.0);
  CHECK(tested.identification.groups[1].name == "legs");
  CHECK(tested.identification.groups[1].weight < 0.5);
  bool named = false;
  for (const std::string& w : tested.identification.warnings) named = named || w.find("'legs' term disagrees") != std::string::npos;
  CHECK(named);
  // Clean data: no down-weighting, the same result as without the test.
  const std::vector<Sample> clean = session(36);
  const CalibrationReport a = calibrate(kModel, kModel.nominal(), clean, terms, plain);
  const CalibrationReport b = calibrate(kModel, kModel.nominal(), clean, terms);
  CHECK(b.identification.groups[1].weight == 1.0);
  CHECK((a.identification.geometry.values() - b.identification.geometry.values()).norm() == 0);
}

TEST_CASE("A per-rod loss on the legs of a mixture names the rods it down-weighted", "[imperfect][robust]") {
  std::vector<Sample> samples = session(37);
  // Three rods far off (0.2 rad).
  std::vector<std::string> bad;
  for (int k : {3, 8, 15}) {
    Sample& s = samples[static_cast<std::size_t>(40 + k)];
    REQUIRE(s.set == sets::kIdentification);
    RodObservation& r = s.rods[1];
    r.u_C = (r.u_C + 0.2 * r.u_C.unitOrthogonal()).normalized();
    bad.push_back(fmt::format("image '{}' rod {}", s.image, r.rod));
  }
  IdentifyOptions options;
  options.group_loss = "cauchy";
  options.group_loss_scale = 3;
  const CalibrationReport r = calibrate(kModel, kModel.nominal(), samples, load_terms(loader(), "joint"), options);
  CHECK(worst_sd(r.identification) < 3);
  const auto& named = r.identification.groups.at(1).downweighted;
  for (const std::string& b : bad) CHECK(std::find(named.begin(), named.end(), b) != named.end());
  CHECK(r.identification.groups.at(0).downweighted.empty());  // the loss is on the legs only
}

TEST_CASE("A variance factor far from 1 is a warning naming the term, the sd scaled on request",
          "[imperfect][variance]") {
  // Board noise 3 times what the observations state: the IKM's variance factor near 9.
  const std::vector<Sample> samples = session(38, kNoise, 3.0);
  const auto terms = load_terms(loader(), "ikm");
  const CalibrationReport as_stated = calibrate(kModel, kModel.nominal(), samples, terms);
  REQUIRE(as_stated.identification.warnings.size() == 1);
  CHECK_THAT(as_stated.identification.warnings[0], Catch::Contains("far from 1") && Catch::Contains("'ikm'"));
  CHECK_FALSE(as_stated.identification.sd_scaled);
  IdentifyOptions scale;
  scale.scale_sd = true;
  const CalibrationReport scaled = calibrate(kModel, kModel.nominal(), samples, terms, scale);
  CHECK(scaled.identification.sd_scaled);
  // Scaled, the sd match the noise actually drawn: 3 times those of the stated noise
  // (within the variance factor's spread over about 200 dof).
  for (std::size_t k = 0; k < scaled.identification.combinations.size(); ++k)
    CHECK(scaled.identification.combinations[k].sd / as_stated.identification.combinations[k].sd ==
          Approx(3.0).epsilon(0.2));
  // A noise model that fits: no warning.
  CHECK(calibrate(kModel, kModel.nominal(), session(38), terms).identification.warnings.empty());
}
