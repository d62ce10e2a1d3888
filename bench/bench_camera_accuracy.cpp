// Camera calibration on rendered views (render_board): the paper's 1024 x 768 camera with
// lens distortion, a 9 x 6 chessboard of 30 mm squares at 0.4 to 0.7 m, tilted up to 40
// degrees, noise 1 grey level, blur 0.7 px, through calibrate_camera() as `pmcal camera
// calibrate` runs it. Run by hand:
//
//   build/bin/bench_camera_accuracy [trials, default 20] [views per trial, default 11] [preset]
//
// preset: plain (default), lab or workshop (the renderer's realism presets), or fx-lab or
// fx-workshop: a soft shadow edge and a glare blob across the board, vignetting and JPEG drawn
// over each plain view (tests/image_effects.hpp; workshop with blur 1 px and noise 2 grey
// levels).
// Per intrinsic: RMS error over trials, mean reported sd, and RMS of error / sd (near 1
// when the sd is honest: calibrate_camera rescales OpenCV 4.6's sd to the residual count,
// opencv#19803); the fraction of trials within 3 sd; then the RMS reprojection error and
// the detected corners' RMS error against the renderer's truth. Views whose detected
// corners are more than 0.5 px RMS from the truth are listed, and the table repeated
// without their trials.
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "image_effects.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera_calibration.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/vision/renderer.hpp"

namespace {

constexpr int kN = 9;  // fx fy cx cy k1 k2 p1 p2 k3, OpenCV's order

/// Sums over trials of squared errors, reported sd and squared error / sd.
struct Stats {
  double err_ss[kN] = {}, sd_sum[kN] = {}, z_ss[kN] = {};
  int within3[kN] = {};
  double rms_ss = 0.0, corner_ss = 0.0;
  int corners = 0, trials = 0;
};

/// A random X_CT with every corner at least `margin` px inside the image, or nullopt.
std::optional<Eigen::Isometry3d> random_view(const pmcal::CameraModel& camera,
                                             const pmcal::BoardSpec& spec, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const Eigen::Vector3d centre_T = 0.5 * spec.corners().back();
  const double distance = 0.4 + 0.3 * uni(rng);
  const double tilt = 40.0 * M_PI / 180.0 * std::sqrt(uni(rng));  // spread over the cone
  const double tilt_axis = 2.0 * M_PI * uni(rng), roll = 2.0 * M_PI * uni(rng);
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear() =
      (Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(tilt_axis), std::sin(tilt_axis), 0.0)) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  // The board centre on the ray of a random pixel.
  const Eigen::Vector2d px(camera.width * (0.2 + 0.6 * uni(rng)),
                           camera.height * (0.2 + 0.6 * uni(rng)));
  const Eigen::Vector2d n = camera.normalised(px);
  X_CT.translation() = distance * Eigen::Vector3d(n.x(), n.y(), 1.0) - X_CT.linear() * centre_T;
  constexpr double margin = 15.0;
  for (const Eigen::Vector3d& p_T : spec.corners()) {
    const std::optional<Eigen::Vector2d> p = camera.project(X_CT * p_T);
    if (!p || p->x() < margin || p->y() < margin || p->x() > camera.width - 1 - margin ||
        p->y() > camera.height - 1 - margin)
      return std::nullopt;
  }
  return X_CT;
}

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 20;
  const int views = argc > 2 ? std::atoi(argv[2]) : 11;
  const std::string preset = argc > 3 ? argv[3] : "plain";
  const bool effects = preset == "fx-lab" || preset == "fx-workshop";
  if (!effects && preset != "plain" && preset != "lab" && preset != "workshop") {
    std::fprintf(stderr, "unknown preset '%s': plain, lab, workshop, fx-lab or fx-workshop\n",
                 preset.c_str());
    return 1;
  }
  pmcal::CameraModel truth = pmcal::paper_camera();
  truth.distortion.resize(5);
  truth.distortion << -0.25, 0.08, 0.001, -0.001, 0.0;  // k1 k2 p1 p2 k3: barrel
  const pmcal::BoardSpec spec = pmcal::parse_board_spec("chessboard:9x6:0.03");
  pmcal::RenderOptions options;
  options.supersampling = 3;  // through the lens, ~1.2 s a view (4: ~2 s)
  options.blur_sigma_px = 0.7;
  options.noise_sd = 1.0;
  if (preset == "fx-workshop") options.blur_sigma_px = 1.0, options.noise_sd = 2.0;
  if (!effects) options.realism = pmcal::parse_realism(preset);

  const char* names[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  const double true_values[kN] = {truth.K(0, 0),       truth.K(1, 1),       truth.K(0, 2),
                                  truth.K(1, 2),       truth.distortion[0], truth.distortion[1],
                                  truth.distortion[2], truth.distortion[3], truth.distortion[4]};
  // Over all trials, and over the trials whose every detection is within kBadPx of the truth.
  constexpr double kBadPx = 0.5;
  Stats all, clean;
  int missed = 0, refused = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int trial = 0; trial < trials; ++trial) {
    std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(trial));
    std::vector<pmcal::CalibrationView> shots;
    double trial_corner_ss = 0.0;
    int trial_corners = 0;
    bool bad = false;
    for (int v = 0; v < views;) {
      const std::optional<Eigen::Isometry3d> X_CT = random_view(truth, spec, rng);
      if (!X_CT) continue;
      options.seed = 100 * static_cast<std::uint64_t>(trial) + static_cast<std::uint64_t>(v);
      pmcal::Rendering r = pmcal::render_board(truth, spec, *X_CT, options);
      if (effects) {
        std::vector<cv::Point2f> px;
        for (const Eigen::Vector2d& p : r.corner_pixels)
          px.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
        r.image = pmcal::testing::apply_effects(
            r.image,
            pmcal::testing::random_effects(preset == "fx-workshop", cv::boundingRect(px), rng));
      }
      ++v;
      // The corners calibrate_camera() will find, against the truth.
      const std::optional<pmcal::BoardDetection> det = pmcal::detect_board(r.image, spec, 10.0);
      if (!det) {
        ++missed;
        continue;
      }
      double view_ss = 0.0, worst = 0.0;
      for (std::size_t i = 0; i < det->ids.size(); ++i) {
        const double e =
            (det->pixels[i] - r.corner_pixels[static_cast<std::size_t>(det->ids[i])]).norm();
        view_ss += e * e;
        worst = std::max(worst, e);
      }
      const double view_rms = std::sqrt(view_ss / static_cast<double>(det->ids.size()));
      if (view_rms > kBadPx) {
        bad = true;
        std::printf(
            "trial %d view %d: detected corners %.3f px RMS from the truth, worst %.2f px\n", trial,
            v - 1, view_rms, worst);
      }
      trial_corner_ss += view_ss;
      trial_corners += static_cast<int>(det->ids.size());
      shots.push_back({std::to_string(v - 1), r.image});
    }
    if (shots.size() < 3) continue;
    pmcal::CameraCalibration cal;
    try {
      cal = pmcal::calibrate_camera(spec, shots);
    } catch (const pmcal::Error& e) {
      ++refused;
      std::printf("trial %d refused: %s\n", trial, e.what());
      continue;
    }
    const double got[kN] = {cal.camera.K(0, 0),       cal.camera.K(1, 1),
                            cal.camera.K(0, 2),       cal.camera.K(1, 2),
                            cal.camera.distortion[0], cal.camera.distortion[1],
                            cal.camera.distortion[2], cal.camera.distortion[3],
                            cal.camera.distortion[4]};
    for (Stats* stats : {&all, &clean}) {
      if (stats == &clean && bad) continue;
      for (int i = 0; i < kN; ++i) {
        const double e = got[i] - true_values[i], sd = cal.stats.intrinsics_sd[i];
        stats->err_ss[i] += e * e;
        stats->sd_sum[i] += sd;
        stats->z_ss[i] += (e / sd) * (e / sd);
        stats->within3[i] += std::abs(e) < 3 * sd;
      }
      stats->rms_ss += cal.stats.rms_px * cal.stats.rms_px;
      stats->corner_ss += trial_corner_ss;
      stats->corners += trial_corners;
      ++stats->trials;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("preset %s: %d trials of %d views (%d views without a board found, %d trials "
              "refused), %.1f s\n",
              preset.c_str(), all.trials, views, missed, refused, seconds);
  for (const Stats* stats : {&all, &clean}) {
    const int n = stats->trials;
    if (n == 0) continue;
    std::printf(
        "\n%s: %d trials\n",
        stats == &all ? "all trials" : "trials whose detections are all within 0.5 px of the truth",
        n);
    std::printf("%-4s %12s %12s %12s %8s %9s\n", "", "truth", "rms_error", "mean_sd", "err/sd",
                "within3sd");
    for (int i = 0; i < kN; ++i)
      std::printf("%-4s %12.6g %12.4g %12.4g %8.3f %8.0f%%\n", names[i], true_values[i],
                  std::sqrt(stats->err_ss[i] / n), stats->sd_sum[i] / n,
                  std::sqrt(stats->z_ss[i] / n), 100.0 * stats->within3[i] / n);
    std::printf("rms reprojection error %.4f px (RMS over trials)\n", std::sqrt(stats->rms_ss / n));
    std::printf("detected corners against the truth: RMS %.4f px over %d corners\n",
                std::sqrt(stats->corner_ss / stats->corners), stats->corners);
  }
  return 0;
}
