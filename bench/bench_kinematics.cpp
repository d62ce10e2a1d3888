// Per-pose cost of the kinematics of each mechanism, through the double interface
// that identifiers and observers call (MechanismModel), with and without the exact
// derivatives that KernelModel computes with ceres::Jet.
//
// Each benchmark cycles through the same 64 reachable poses (sample_workspace with
// a fixed seed), so one iteration is one call at one pose. The DKM starts from the
// default seed (the workspace centre), as a caller without a better guess would.
//
//   build-bench/bin/bench_kinematics --benchmark_min_time=0.2
#include <benchmark/benchmark.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "gough_kernel.hpp"
#include "h4_kernel.hpp"
#include "i4_kernel.hpp"
#include "pmcal/core/mechanism.hpp"

namespace {

constexpr int kPoses = 64;  // a power of two, so that cycling is a mask
constexpr std::uint64_t kSeed = 20040426;

/// A model, its nominal geometry, and a fixed set of poses with their joint values.
struct Fixture {
  std::shared_ptr<const pmcal::MechanismModel> model;
  Eigen::VectorXd xi;
  std::vector<Eigen::VectorXd> X, q;
};

template <class Model>
Fixture make_fixture() {
  Fixture f;
  f.model = std::make_shared<const Model>();
  f.xi = f.model->nominal().values();
  std::mt19937_64 rng(kSeed);
  f.X = pmcal::sample_workspace(*f.model, f.model->nominal(), kPoses, rng);
  for (const auto& X : f.X) f.q.push_back(f.model->ikm(f.xi, X));
  return f;
}

/// One operation at pose k of a fixture (a captureless lambda: no std::function overhead).
using Operation = void (*)(const Fixture&, int k);

struct NamedOperation {
  const char* name;
  Operation run;
};

const std::vector<NamedOperation>& operations() {
  using Eigen::MatrixXd;
  static const std::vector<NamedOperation> ops = {
      {"ikm",
       [](const Fixture& f, int k) { benchmark::DoNotOptimize(f.model->ikm(f.xi, f.X[k])); }},
      {"ikm+dq_dxi",
       [](const Fixture& f, int k) {
         MatrixXd dq_dxi;
         benchmark::DoNotOptimize(f.model->ikm(f.xi, f.X[k], &dq_dxi));
         benchmark::DoNotOptimize(dq_dxi.data());
       }},
      {"dkm",
       [](const Fixture& f, int k) { benchmark::DoNotOptimize(f.model->dkm(f.xi, f.q[k])); }},
      {"dkm+dX_dxi",
       [](const Fixture& f, int k) {
         MatrixXd dX_dxi;
         benchmark::DoNotOptimize(f.model->dkm(f.xi, f.q[k], nullptr, &dX_dxi));
         benchmark::DoNotOptimize(dX_dxi.data());
       }},
      {"jacobian",
       [](const Fixture& f, int k) { benchmark::DoNotOptimize(f.model->jacobian(f.xi, f.X[k])); }},
      {"jacobian+dJ_dxi+dJ_dX",
       [](const Fixture& f, int k) {
         MatrixXd dJ_dxi, dJ_dX;
         benchmark::DoNotOptimize(f.model->jacobian(f.xi, f.X[k], &dJ_dxi, &dJ_dX));
         benchmark::DoNotOptimize(dJ_dxi.data());
         benchmark::DoNotOptimize(dJ_dX.data());
       }},
      {"legs",
       [](const Fixture& f, int k) { benchmark::DoNotOptimize(f.model->legs(f.xi, f.X[k])); }},
      {"legs+jacobians",
       [](const Fixture& f, int k) {
         std::vector<pmcal::RodJacobians> jacobians;
         benchmark::DoNotOptimize(f.model->legs(f.xi, f.X[k], &jacobians));
         benchmark::DoNotOptimize(jacobians.data());
       }},
  };
  return ops;
}

void run(benchmark::State& state, const Fixture& f, Operation op) {
  int k = 0;
  for (auto _ : state) {
    op(f, k);
    k = (k + 1) & (kPoses - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

int main(int argc, char** argv) {
  // Built once, before any timing; the fixtures outlive the benchmarks.
  static const std::vector<Fixture> fixtures = {make_fixture<pmcal::i4::I4Model>(),
                                                make_fixture<pmcal::gough::GoughModel>(),
                                                make_fixture<pmcal::h4::H4Model>()};
  for (const Fixture& f : fixtures)
    for (const NamedOperation& op : operations())
      benchmark::RegisterBenchmark((f.model->name() + "/" + op.name).c_str(), run, std::cref(f),
                                   op.run)
          ->Unit(benchmark::kNanosecond);

  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
