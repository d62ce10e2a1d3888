// The end-effector (IKM) and legs error terms, alone and mixed with the Jacobian
// term, on simulated I4 data: derivatives, noise-free recovery, robustness.
#include <random>

#include "i4_scenario.hpp"
#include "pmcal/identification/frame_terms.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/identification/jacobian_method.hpp"
#include "combinations.hpp"
#include "pmcal_catch.hpp"

using Eigen::MatrixXd;
using Eigen::VectorXd;
using namespace pmcal;
using testing::combinations;

namespace {

const i4::I4Model kModel;

struct Problem {
  std::vector<Sample> samples;
  FrameUnknowns unknowns;
  std::vector<const Sample*> identification;
  std::vector<Sample> predicted;  ///< what the a priori model predicts: for the analysis
  std::vector<const Sample*> predicted_identification() const {
    std::vector<const Sample*> out;
    for (const Sample& s : predicted) out.push_back(&s);
    return out;
  }
};

Problem make_problem(const ParameterSet& truth, int poses, std::uint64_t seed, const NoiseLevels& noise = {}) {
  Problem p;
  p.samples = testing::i4_session(kModel, truth, poses, seed, noise);
  std::mt19937_64 rng(seed + 1);
  for (Sample& s : p.samples) add_noise(s, noise, rng);
  p.identification = select(p.samples, sets::kIdentification);
  // The camera is located with the a priori geometry, as a user would.
  p.unknowns.reference = initial_setup(kModel, kModel.nominal().values(), p.identification);
  p.predicted = predicted_samples(kModel, kModel.nominal().values(), p.unknowns.reference, p.identification);
  return p;
}

void check_derivatives(const std::vector<ResidualBlock>& blocks, const VectorXd& xi, const VectorXd& nu) {
  for (const ResidualBlock& block : blocks) {
    MatrixXd J_xi, J_nu;
    block(xi, nu, &J_xi, &J_nu);
    const auto fd = [&](bool over_xi) {
      const VectorXd& x0 = over_xi ? xi : nu;
      MatrixXd D(J_xi.rows(), x0.size());
      for (Eigen::Index j = 0; j < x0.size(); ++j) {
        VectorXd a = x0, b = x0;
        a[j] += 1e-7;
        b[j] -= 1e-7;
        D.col(j) = over_xi ? (block(a, nu, nullptr, nullptr) - block(b, nu, nullptr, nullptr)) / 2e-7
                           : (block(xi, a, nullptr, nullptr) - block(xi, b, nullptr, nullptr)) / 2e-7;
      }
      return D;
    };
    const double scale = std::max({1.0, J_xi.cwiseAbs().maxCoeff(), J_nu.cwiseAbs().maxCoeff()});
    CHECK((J_xi - fd(true)).cwiseAbs().maxCoeff() < 1e-5 * scale);
    CHECK((J_nu - fd(false)).cwiseAbs().maxCoeff() < 1e-5 * scale);
  }
}

}  // namespace

TEST_CASE("initial_setup explains noise-free board poses exactly", "[frames]") {
  const ParameterSet truth = testing::i4_truth();
  std::vector<Sample> samples = testing::i4_session(kModel, truth, 20, 1);
  const Setup found = initial_setup(kModel, truth.values(), select(samples, sets::kIdentification));
  const Setup expected = testing::i4_setup();
  // The rotations are determined; the board offset along z_B trades with the camera
  // position (the I4 turns about z_B only), so compare what the camera sees.
  CHECK((found.X_CB.linear() - expected.X_CB.linear()).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((found.X_ET.linear() - expected.X_ET.linear()).cwiseAbs().maxCoeff() < 1e-9);
  for (const Sample* s : select(samples, sets::kIdentification)) {
    const Eigen::Isometry3d X_CT = found.X_CB * kModel.end_effector(truth.values(), kModel.dkm(truth.values(), s->q)) * found.X_ET;
    CHECK((X_CT.matrix() - s->board->X_CT.matrix()).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("the shift along the I4's shared rotation axis is found where a score peaks",
          "[frames]") {
  const ParameterSet truth = testing::i4_truth();
  const std::vector<Sample> samples = testing::i4_session(kModel, truth, 20, 1);
  const auto boards = select(samples, sets::kIdentification);
  const Setup expected = testing::i4_setup();
  const Setup found = initial_setup(kModel, truth.values(), boards);
  // The free direction, worked out by hand: p_CT = R_CB (p_BE + R_BE p_ET) + p_CB stays put
  // for every R_BE = Rz(theta) when p_CB moves by s R_CB z_B and p_ET by -s z_E.
  const auto shift = shared_axis_shift(kModel, truth.values(), found, boards);
  REQUIRE(shift);
  const Eigen::Vector3d z_B_C = expected.X_CB.linear().col(2);
  CHECK(std::abs(std::abs(shift->first.dot(z_B_C)) - 1.0) < 1e-9);
  CHECK((shift->second + shift->first.dot(z_B_C) * Eigen::Vector3d::UnitZ()).norm() < 1e-9);
  // A score that peaks at the true camera position: the scan lands within its finest step.
  const Setup resolved = resolve_shared_axis(kModel, truth.values(), found, boards, [&](const Setup& s) {
    return -(s.X_CB.translation() - expected.X_CB.translation()).norm();
  });
  CHECK((resolved.X_CB.translation() - expected.X_CB.translation()).norm() < 3e-4);
  CHECK((resolved.X_ET.translation() - expected.X_ET.translation()).norm() < 3e-4);
}

TEST_CASE("IKM and legs residual derivatives equal central differences", "[frames][derivatives]") {
  const NoiseLevels noise{1e-4, 1e-3, 1e-3, 1e-3};
  const Problem p = make_problem(testing::i4_truth(), 5, 2, noise);
  const VectorXd xi = kModel.nominal().values();
  VectorXd nu(12);
  nu << 1e-3, -2e-3, 5e-4, 1e-3, 2e-3, -1e-3, 2e-3, 1e-3, -1e-3, 1e-3, 0, 2e-3;
  check_derivatives(ikm_blocks(kModel, xi, p.unknowns, p.identification), xi, nu);
  check_derivatives(leg_blocks(kModel, p.unknowns, p.identification), xi, nu);
}

TEST_CASE("Noise-free data: IKM, legs and joint estimation recover the identifiable combinations",
          "[frames]") {
  const ParameterSet truth = testing::i4_truth();
  const Problem p = make_problem(truth, 20, 3);
  const VectorXd xi0 = kModel.nominal().values();
  const auto ikm = ikm_blocks(kModel, xi0, p.unknowns, p.identification);
  const auto legs = leg_blocks(kModel, p.unknowns, p.identification);
  const auto ikm_a = ikm_blocks(kModel, xi0, p.unknowns, p.predicted_identification());
  const auto legs_a = leg_blocks(kModel, p.unknowns, p.predicted_identification());
  const BaseAxes axes = estimate_base_axes(kModel, xi0, select(p.samples, sets::kBaseRotation),
                                           select(p.samples, sets::kBaseTranslation), 3);
  const auto jac = jacobian_blocks(kModel, measure_jacobians(kModel, xi0, axes, p.identification));
  const auto concat = [](std::vector<std::vector<ResidualBlock>> parts) {
    std::vector<ResidualBlock> all;
    for (auto& part : parts) all.insert(all.end(), part.begin(), part.end());
    return all;
  };
  // Every measurement once: boards through the IKM term, rods through the legs term.
  const auto joint = concat({ikm, legs}), joint_a = concat({ikm_a, legs_a});
  const auto mixture = concat({ikm, jac}), mixture_a = concat({ikm_a, jac});
  struct Case { const char* name; const std::vector<ResidualBlock>* blocks; const std::vector<ResidualBlock>* analysis; };
  for (const Case& c : {Case{"ikm", &ikm, &ikm_a}, Case{"legs", &legs, &legs_a}, Case{"joint", &joint, &joint_a},
                      Case{"ikm + jacobian", &mixture, &mixture_a}}) {
    const char* name = c.name;
    INFO("method " << name);
    const Identification r = identify(kModel.nominal(), *c.blocks, 20, {}, p.unknowns.start(), c.analysis);
    const VectorXd c_true = combinations(r.identifiability, truth);
    const VectorXd c_found = combinations(r.identifiability, r.geometry);
    CHECK(r.identifiability.rank >= 4);
    CHECK((c_found - c_true).cwiseAbs().maxCoeff() < 1e-8);
    // The paper's four are among what each method identifies.
    CHECK((testing::i4_combinations(r.geometry) - testing::i4_combinations(truth)).cwiseAbs().maxCoeff() < 1e-8);
  }
}

TEST_CASE("A robust loss keeps 10% gross leg outliers from spoiling the legs estimate", "[frames][robust]") {
  const ParameterSet truth = testing::i4_truth();
  const NoiseLevels noise{1e-4, 1e-3, 1e-3, 1e-3};
  Problem clean = make_problem(truth, 30, 4, noise);
  const auto error_of = [&](const Problem& p, const IdentifyOptions& options, Identification* out = nullptr) {
    const auto analysis = leg_blocks(kModel, p.unknowns, p.predicted_identification());
    const Identification r = identify(kModel.nominal(), leg_blocks(kModel, p.unknowns, p.identification),
                                      30, options, p.unknowns.start(), &analysis);
    if (out) *out = r;
    return (testing::i4_combinations(r.geometry) - testing::i4_combinations(truth)).norm();
  };
  const double clean_error = error_of(clean, {});
  Problem dirty = clean;
  std::mt19937_64 rng(9);
  int corrupted = 0;
  for (Sample& s : dirty.samples) {
    if (s.set != sets::kIdentification) continue;
    for (RodObservation& rod : s.rods)
      if (std::uniform_real_distribution<double>(0, 1)(rng) < 0.1) {
        // A gross error: the rod seen 3 degrees off.
        rod.u_C = (Eigen::AngleAxisd(0.05, rod.u_C.unitOrthogonal()) * rod.u_C).normalized();
        ++corrupted;
      }
  }
  dirty.identification = select(dirty.samples, sets::kIdentification);
  REQUIRE(corrupted > 10);
  Identification robust;
  const double robust_error = error_of(dirty, {"cauchy", 3.0}, &robust);
  const double plain_error = error_of(dirty, {});
  INFO("clean " << clean_error << ", robust " << robust_error << ", plain " << plain_error);
  CHECK(robust_error < 2 * clean_error);
  CHECK(plain_error > robust_error);
  CHECK_FALSE(robust.downweighted.empty());
}

TEST_CASE("Monte Carlo: IKM and legs estimates spread as their reported bounds", "[frames][montecarlo]") {
  const ParameterSet truth = testing::i4_truth();
  const NoiseLevels noise{1e-4, 5e-4, 1e-3, 1e-3};
  constexpr int kTrials = 200;
  // One design (poses, camera, and the weights' linearisation), fresh noise each trial.
  const std::vector<Sample> clean = testing::i4_session(kModel, truth, 20, 42, noise);
  for (const char* method : {"ikm", "legs"}) {
    std::vector<Eigen::Vector4d> estimates;
    Eigen::Vector4d bound = Eigen::Vector4d::Zero();
    for (int t = 0; t < kTrials; ++t) {
      std::vector<Sample> samples = clean;
      std::mt19937_64 rng(5000 + t);
      for (Sample& s : samples) add_noise(s, noise, rng);
      const auto identification = select(samples, sets::kIdentification);
      FrameUnknowns unknowns;
      unknowns.reference = initial_setup(kModel, kModel.nominal().values(), identification);
      const std::vector<Sample> predicted = predicted_samples(kModel, kModel.nominal().values(), unknowns.reference, identification);
      std::vector<const Sample*> pp;
      for (const Sample& s : predicted) pp.push_back(&s);
      const bool ikm = std::string(method) == "ikm";
      const auto blocks = ikm ? ikm_blocks(kModel, kModel.nominal().values(), unknowns, identification)
                              : leg_blocks(kModel, unknowns, identification);
      const auto analysis = ikm ? ikm_blocks(kModel, kModel.nominal().values(), unknowns, pp)
                                : leg_blocks(kModel, unknowns, pp);
      const Identification r = identify(kModel.nominal(), blocks, 20, {}, unknowns.start(), &analysis);
      estimates.push_back(testing::i4_combinations(r.geometry));
      bound += testing::i4_combination_sd(r) / kTrials;
    }
    Eigen::Vector4d mean = Eigen::Vector4d::Zero(), var = Eigen::Vector4d::Zero();
    for (const auto& e : estimates) mean += e / kTrials;
    for (const auto& e : estimates) var += (e - mean).cwiseAbs2() / (kTrials - 1);
    const Eigen::Vector4d truth_c = testing::i4_combinations(truth);
    for (int i = 0; i < 4; ++i) {
      const double spread = std::sqrt(var[i]);
      INFO(method << " combination " << i << ": spread " << spread << ", bound " << bound[i] << ", ratio " << spread / bound[i]);
      CHECK(spread / bound[i] == Approx(1.0).margin(0.2));
      CHECK(std::abs(mean[i] - truth_c[i]) < 3 * spread / std::sqrt(kTrials));
    }
  }
}

TEST_CASE("locating the camera refuses too few board poses or a sample without one", "[frames]") {
  const ParameterSet truth = testing::i4_truth();
  const std::vector<Sample> samples = testing::i4_session(kModel, truth, 20, 1);
  auto boards = select(samples, sets::kIdentification);
  const Setup found = initial_setup(kModel, truth.values(), boards);
  // One pose leaves three free directions, not one: no shift can be singled out.
  CHECK_THROWS_AS(shared_axis_shift(kModel, truth.values(), found, {boards.front()}), InputError);
  Sample blind = *boards.front();
  blind.board.reset();
  boards.push_back(&blind);
  CHECK_THROWS_WITH(refine_setup(kModel, truth.values(), found, boards),
                    Catch::Contains(blind.image) && Catch::Contains("no board pose"));
}
