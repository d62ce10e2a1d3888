// Per-frame cost of the observers on a rendered 1024 x 768 image of the I4's
// built-in scene: the board observer (detection + PnP + covariance), the legs
// observer (all eight rods), and rejecting a frame without a board: the scene without
// it, uniform noise, a uniform grey.
//
//   build/bench/bench_vision --benchmark_min_time=0.5
//   (one core: taskset -c 0 build/bench/bench_vision)
#include <benchmark/benchmark.h>

#include "i4_kernel.hpp"
#include "pmcal/observer.hpp"
#include "pmcal/renderer.hpp"
#include "pmcal/scene_file.hpp"

namespace {

const pmcal::i4::I4Model kModel;

struct Frame {
  pmcal::ObserverContext context;
  pmcal::Sample sample;
  cv::Mat image, no_board, noise, uniform;
  std::shared_ptr<const pmcal::Observer> board, legs;
};

const Frame& frame() {
  static const Frame f = [] {
    Frame f;
    const pmcal::SceneFile file = pmcal::default_scene("i4");
    pmcal::Scene scene;
    scene.model = &kModel;
    scene.xi = kModel.nominal().values();
    Eigen::VectorXd X(4);
    X << 0.75, 0.0, -0.6, 0.0;
    scene.q = kModel.ikm(scene.xi, X);
    scene.setup.X_CB = file.X_BC.inverse();
    scene.setup.X_ET = file.X_ET;
    scene.camera = file.camera;
    scene.board = file.board;
    pmcal::RenderOptions options = file.render;
    f.image = pmcal::render(scene, options).image;
    options.draw_board = false;
    f.no_board = pmcal::render(scene, options).image;
    f.noise.create(f.image.size(), CV_8U);
    cv::RNG rng(7);
    rng.fill(f.noise, cv::RNG::UNIFORM, 0, 256);
    f.uniform = cv::Mat(f.image.size(), CV_8U, cv::Scalar(128));
    f.context.model = &kModel;
    f.context.xi = scene.xi;
    f.context.camera = scene.camera;
    f.context.board = scene.board;
    f.context.setup = scene.setup;
    f.sample.image = "bench";
    f.sample.q = scene.q;
    const pmcal::PluginLoader loader({PMCAL_BENCH_PLUGIN_DIR}, false);
    f.board = pmcal::load_observer(loader, "board");
    f.legs = pmcal::load_observer(loader, "legs");
    return f;
  }();
  return f;
}

void run(benchmark::State& state, const pmcal::Observer& observer, const cv::Mat& image) {
  const Frame& f = frame();
  std::size_t found = 0;
  for (auto _ : state) {
    pmcal::Sample sample = f.sample;
    const auto report = observer.observe(f.context, image, sample, nullptr);
    found = sample.rods.size() + (sample.board ? 1 : 0);
    benchmark::DoNotOptimize(report);
  }
  state.counters["measured"] = static_cast<double>(found);
}

void BM_BoardObserver(benchmark::State& state) { run(state, *frame().board, frame().image); }
void BM_LegsObserver(benchmark::State& state) { run(state, *frame().legs, frame().image); }
void BM_RejectFrameWithoutBoard(benchmark::State& state) {
  run(state, *frame().board, frame().no_board);
}

void BM_RejectNoiseFrame(benchmark::State& state) { run(state, *frame().board, frame().noise); }
void BM_RejectUniformFrame(benchmark::State& state) { run(state, *frame().board, frame().uniform); }

BENCHMARK(BM_BoardObserver)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LegsObserver)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RejectFrameWithoutBoard)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RejectNoiseFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RejectUniformFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
