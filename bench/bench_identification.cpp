// Cost of identifying the I4 with the Jacobian method (eq. 8) against the number
// of identification poses: measured Jacobians prepared once, then the full
// identify() (identifiability analysis, Levenberg-Marquardt, covariance).
#include <benchmark/benchmark.h>

#include "gough_kernel.hpp"
#include "i4_scenario.hpp"
#include "pmcal/identification/frame_terms.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/identification/jacobian_method.hpp"

namespace {

void BM_JacobianMethod(benchmark::State& state) {
  const pmcal::i4::I4Model model;
  const auto poses = static_cast<int>(state.range(0));
  const pmcal::NoiseLevels noise{0, 0, 1e-3, 1e-3};
  std::vector<pmcal::Sample> samples = pmcal::testing::i4_session(model, pmcal::testing::i4_truth(), poses, 7, noise);
  std::mt19937_64 rng(8);
  for (auto& s : samples) pmcal::add_noise(s, noise, rng);
  const Eigen::VectorXd nominal = model.nominal().values();
  const pmcal::BaseAxes axes =
      pmcal::estimate_base_axes(model, nominal, pmcal::select(samples, pmcal::sets::kBaseRotation),
                                pmcal::select(samples, pmcal::sets::kBaseTranslation), 3);
  const auto measured =
      pmcal::measure_jacobians(model, nominal, axes, pmcal::select(samples, pmcal::sets::kIdentification));
  const std::vector<pmcal::ResidualBlock> blocks = pmcal::jacobian_blocks(model, measured);
  for (auto _ : state) {
    const pmcal::Identification result = pmcal::identify(model.nominal(), blocks, poses);
    benchmark::DoNotOptimize(result.geometry.values().data());
  }
  state.SetComplexityN(poses);
  state.counters["poses"] = poses;
}
BENCHMARK(BM_JacobianMethod)->Arg(20)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);

/// The IKM (range 0) or legs (range 1) term at 20 poses, with the camera and board unknowns.
void BM_FrameMethod(benchmark::State& state) {
  const pmcal::i4::I4Model model;
  const bool legs = state.range(0) == 1;
  const pmcal::NoiseLevels noise{1e-4, 5e-4, 1e-3, 1e-3};
  std::vector<pmcal::Sample> samples = pmcal::testing::i4_session(model, pmcal::testing::i4_truth(), 20, 7, noise);
  std::mt19937_64 rng(8);
  for (auto& s : samples) pmcal::add_noise(s, noise, rng);
  const auto identification = pmcal::select(samples, pmcal::sets::kIdentification);
  const Eigen::VectorXd nominal = model.nominal().values();
  pmcal::FrameUnknowns unknowns;
  unknowns.reference = pmcal::initial_setup(model, nominal, identification);
  const std::vector<pmcal::Sample> predicted = pmcal::predicted_samples(model, nominal, unknowns.reference, identification);
  std::vector<const pmcal::Sample*> pp;
  for (const auto& s : predicted) pp.push_back(&s);
  const auto blocks = legs ? pmcal::leg_blocks(model, unknowns, identification)
                           : pmcal::ikm_blocks(model, nominal, unknowns, identification);
  const auto analysis = legs ? pmcal::leg_blocks(model, unknowns, pp) : pmcal::ikm_blocks(model, nominal, unknowns, pp);
  for (auto _ : state) {
    const pmcal::Identification result =
        pmcal::identify(model.nominal(), blocks, 20, {}, unknowns.start(), &analysis);
    benchmark::DoNotOptimize(result.geometry.values().data());
  }
  state.SetLabel(legs ? "legs, 20 poses" : "ikm, 20 poses");
}
BENCHMARK(BM_FrameMethod)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

/// The Gough-Stewart at 30 poses, 30 free parameters: ikm (range 0), legs (1) or the
/// Jacobian method from leg lines (2), one identify() from the nominal geometry.
void BM_Gough(benchmark::State& state) {
  const pmcal::gough::GoughModel model;
  const pmcal::NoiseLevels noise{1e-4, 1e-3, 3e-4, 3e-4};
  const Eigen::VectorXd xi = model.nominal().values();
  pmcal::Setup setup;
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  X_BC.translation() = Eigen::Vector3d(0.2, 0.1, 1.8);
  setup.X_CB = X_BC.inverse();
  std::mt19937_64 rng(3);
  std::vector<pmcal::Sample> samples;
  for (const auto& X : pmcal::sample_workspace(model, model.nominal(), 60, rng)) {
    const Eigen::VectorXd q = model.ikm(xi, X);
    // Away from the stroke ends, where a noisy board pose would leave it.
    if (samples.size() == 30 || q.minCoeff() < 0.02 || q.maxCoeff() > 0.28) continue;
    samples.push_back(pmcal::observe(model, xi, setup, q, "identification", noise));
    pmcal::add_noise(samples.back(), noise, rng);
  }
  std::vector<const pmcal::Sample*> ids;
  for (const auto& s : samples) ids.push_back(&s);
  pmcal::FrameUnknowns unknowns;
  unknowns.reference = pmcal::initial_setup(model, xi, ids);
  const std::vector<pmcal::Sample> predicted = pmcal::predicted_samples(model, xi, unknowns.reference, ids);
  std::vector<const pmcal::Sample*> pp;
  for (const auto& s : predicted) pp.push_back(&s);
  const auto make = [&](const std::vector<const pmcal::Sample*>& on) {
    switch (state.range(0)) {
      case 0: return pmcal::ikm_blocks(model, xi, unknowns, on);
      case 1: return pmcal::leg_blocks(model, unknowns, on);
      default: return pmcal::line_jacobian_blocks(model, xi, unknowns, on);
    }
  };
  const auto blocks = make(ids), analysis = make(pp);
  for (auto _ : state) {
    const pmcal::Identification result = pmcal::identify(model.nominal(), blocks, 30, {}, unknowns.start(), &analysis);
    benchmark::DoNotOptimize(result.geometry.values().data());
  }
  state.SetLabel(state.range(0) == 0 ? "gough ikm" : state.range(0) == 1 ? "gough legs" : "gough jacobian (lines)");
}
BENCHMARK(BM_Gough)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
