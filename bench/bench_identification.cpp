// Cost of identifying the I4 with the Jacobian method (eq. 8) against the number
// of identification poses: measured Jacobians prepared once, then the full
// identify() (identifiability analysis, Levenberg-Marquardt, covariance).
#include <benchmark/benchmark.h>

#include "i4_scenario.hpp"
#include "pmcal/frame_terms.hpp"
#include "pmcal/identify.hpp"
#include "pmcal/jacobian_method.hpp"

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

}  // namespace

BENCHMARK_MAIN();
