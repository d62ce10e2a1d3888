// Per-frame cost of the observers on a rendered 1024 x 768 image of the I4's
// built-in scene (chessboard) and of the default experiment's (ChArUco board): the
// board observer (detection + PnP + covariance) with the camera pose known (the board
// looked for where the model predicts it) and without (the whole frame searched), the
// legs observer (all eight rods), and rejecting a frame without a board: the scene
// without it, uniform noise, a uniform grey; rendering a frame at each realism preset
// on one thread (BM_RenderPreset).
//
//   build/bench/bench_vision --benchmark_min_time=0.5
//   (one core: taskset -c 0 build/bench/bench_vision)
#include <benchmark/benchmark.h>

#include "i4_kernel.hpp"
#include "pmcal/vision/observer.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"

namespace {

const pmcal::i4::I4Model kModel;

struct Frame {
  pmcal::ObserverContext context, cold;  ///< with the camera pose, and without
  pmcal::Sample sample;
  cv::Mat image, no_board, noise, uniform;
  std::shared_ptr<const pmcal::Observer> board, legs;
};

/// Board 0: the built-in scene's chessboard; 1: the default experiment's ChArUco board.
Frame make_frame(int board) {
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
  if (board == 1) {
    scene.board = pmcal::parse_board_spec("charuco:8x6:0.05:0.037");
    scene.setup.X_ET.translation() << -0.15, 0.1, 0.3;
  }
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
  // The camera pose as the observers get it, located from board poses: 2 mm and 1 mrad off.
  f.context.setup = scene.setup;
  f.context.setup->X_CB.pretranslate(Eigen::Vector3d(0.0012, -0.0016, 0.0));
  f.context.setup->X_CB.prerotate(Eigen::AngleAxisd(0.001, Eigen::Vector3d(1, 1, 0).normalized()));
  f.cold = f.context;
  f.cold.setup.reset();
  f.sample.image = "bench";
  f.sample.q = scene.q;
  const pmcal::PluginLoader loader({PMCAL_BENCH_PLUGIN_DIR}, false);
  f.board = pmcal::load_observer(loader, "board");
  f.legs = pmcal::load_observer(loader, "legs");
  return f;
}

const Frame& frame(int board) {
  static const Frame frames[2] = {make_frame(0), make_frame(1)};
  return frames[board];
}

/// state.range(0): 1 with the camera pose known, 0 without; range(1): the board (make_frame).
void run(benchmark::State& state, bool legs, cv::Mat Frame::*image) {
  const Frame& f = frame(static_cast<int>(state.range(1)));
  const pmcal::Observer& observer = legs ? *f.legs : *f.board;
  const bool with_pose = state.range(0) != 0;
  std::size_t found = 0;
  for (auto _ : state) {
    pmcal::Sample sample = f.sample;
    const auto report =
        observer.observe(with_pose ? f.context : f.cold, f.*image, sample, nullptr);
    found = sample.rods.size() + (sample.board ? 1 : 0);
    benchmark::DoNotOptimize(report);
  }
  state.counters["measured"] = static_cast<double>(found);
}

void BM_BoardObserver(benchmark::State& state) { run(state, false, &Frame::image); }
void BM_LegsObserver(benchmark::State& state) { run(state, true, &Frame::image); }
void BM_RejectFrameWithoutBoard(benchmark::State& state) { run(state, false, &Frame::no_board); }
void BM_RejectNoiseFrame(benchmark::State& state) { run(state, false, &Frame::noise); }
void BM_RejectUniformFrame(benchmark::State& state) { run(state, false, &Frame::uniform); }

/// {pose known, board}: both boards, with the camera pose and without.
void board_args(benchmark::internal::Benchmark* b) {
  b->Args({1, 0})->Args({0, 0})->Args({1, 1})->Args({0, 1})->Unit(benchmark::kMillisecond);
}
BENCHMARK(BM_BoardObserver)->Apply(board_args);
BENCHMARK(BM_LegsObserver)->Args({1, 0})->Args({1, 1})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RejectFrameWithoutBoard)->Apply(board_args);
BENCHMARK(BM_RejectNoiseFrame)->Apply(board_args);
BENCHMARK(BM_RejectUniformFrame)->Apply(board_args);

/// Rendering one frame of the I4's built-in scene (its bodies, supersampling 4, the
/// default pose) at realism state.range(0) = plain, lab, workshop, on one thread.
void BM_RenderPreset(benchmark::State& state) {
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
  options.realism = static_cast<pmcal::Realism>(state.range(0));
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  for (auto _ : state) {
    options.seed += 1;  // each frame its own draw of the preset's effects
    benchmark::DoNotOptimize(pmcal::render(scene, options));
  }
  cv::setNumThreads(threads);
  state.SetLabel(pmcal::realism_name(options.realism));
}
BENCHMARK(BM_RenderPreset)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
