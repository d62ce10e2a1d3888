// Camera calibration on rendered views (render_board): the paper's 1024 x 768 camera with
// lens distortion, a 9 x 6 chessboard of 30 mm squares at 0.4 to 0.7 m, tilted up to 40
// degrees, noise 1 grey level, blur 0.7 px. Each trial calibrates from its own views as
// `pmcal camera calibrate` does (apps/camera_command.cpp: detect_board, then
// cv::calibrateCamera with the same flags and criteria; the calibration itself lives in the
// app only, so it is called here the same way). Run by hand:
//
//   build/bin/bench_camera_accuracy [trials, default 20] [views per trial, default 11]
//
// Per intrinsic: RMS error over trials, mean reported sd, and RMS of error / sd (near 1
// when the sd is honest); then the RMS reprojection error and the detected corners' RMS
// error against the renderer's truth. err/sd' uses OpenCV's sd rescaled by
// sqrt((N - k) / (2N - k)), N corners and k unknowns: OpenCV 4.6 estimates the noise
// variance as the squared residuals over N - k, not over the 2N - k residuals
// (opencv#19803), which inflates its sd by ~1.47 here. Views whose detected corners are
// more than 0.5 px RMS from the truth are listed, and the table repeated without their
// trials.
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <random>
#include <vector>

#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/vision/renderer.hpp"

namespace {

constexpr int kN = 9;  // fx fy cx cy k1 k2 p1 p2 k3, OpenCV's order

/// Sums over trials of squared errors, reported sd and squared error / sd.
struct Stats {
  double err_ss[kN] = {}, sd_sum[kN] = {}, z_ss[kN] = {}, z2_ss[kN] = {};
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
  pmcal::CameraModel truth = pmcal::paper_camera();
  truth.distortion.resize(5);
  truth.distortion << -0.25, 0.08, 0.001, -0.001, 0.0;  // k1 k2 p1 p2 k3: barrel
  const pmcal::BoardSpec spec = pmcal::parse_board_spec("chessboard:9x6:0.03");
  pmcal::RenderOptions options;
  options.supersampling = 3;  // through the lens, ~1.2 s a view (4: ~2 s)
  options.blur_sigma_px = 0.7;
  options.noise_sd = 1.0;

  const char* names[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  const double true_values[kN] = {truth.K(0, 0),       truth.K(1, 1),       truth.K(0, 2),
                                  truth.K(1, 2),       truth.distortion[0], truth.distortion[1],
                                  truth.distortion[2], truth.distortion[3], truth.distortion[4]};
  // Over all trials, and over the trials whose every detection is within kBadPx of the truth.
  constexpr double kBadPx = 0.5;
  Stats all, clean;
  int missed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int trial = 0; trial < trials; ++trial) {
    std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(trial));
    std::vector<std::vector<cv::Point3f>> object;
    std::vector<std::vector<cv::Point2f>> image;
    double trial_corner_ss = 0.0;
    int trial_corners = 0;
    bool bad = false;
    for (int v = 0; v < views;) {
      const std::optional<Eigen::Isometry3d> X_CT = random_view(truth, spec, rng);
      if (!X_CT) continue;
      options.seed = 100 * static_cast<std::uint64_t>(trial) + static_cast<std::uint64_t>(v);
      const pmcal::Rendering r = pmcal::render_board(truth, spec, *X_CT, options);
      ++v;
      const std::optional<pmcal::BoardDetection> det = pmcal::detect_board(r.image, spec, 10.0);
      if (!det) {
        ++missed;
        continue;
      }
      std::vector<cv::Point3f> o;
      std::vector<cv::Point2f> q;
      double view_ss = 0.0, worst = 0.0;
      for (std::size_t i = 0; i < det->ids.size(); ++i) {
        const auto id = static_cast<std::size_t>(det->ids[i]);
        const Eigen::Vector3d p = spec.corners()[id];
        o.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
        q.emplace_back(static_cast<float>(det->pixels[i].x()),
                       static_cast<float>(det->pixels[i].y()));
        const double e = (det->pixels[i] - r.corner_pixels[id]).norm();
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
      object.push_back(std::move(o));
      image.push_back(std::move(q));
    }
    if (object.size() < 3) continue;
    // As apps/camera_command.cpp: flags 0 (k1 k2 p1 p2 k3 free), the same criteria.
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12);
    cv::Mat K, D, sd, sd_extrinsics, per_view;
    std::vector<cv::Mat> rvecs, tvecs;
    const double rms = cv::calibrateCamera(object, image, cv::Size(truth.width, truth.height), K, D,
                                           rvecs, tvecs, sd, sd_extrinsics, per_view, 0, criteria);
    K.convertTo(K, CV_64F);
    D.convertTo(D, CV_64F);
    sd.convertTo(sd, CV_64F);
    const double got[kN] = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                            K.at<double>(1, 2), D.at<double>(0),    D.at<double>(1),
                            D.at<double>(2),    D.at<double>(3),    D.at<double>(4)};
    // OpenCV 4.6 divides the squared residuals by (points - unknowns), not by (2 points -
    // unknowns) (opencv#19803): its sd rescaled to the residual count.
    const double points = trial_corners, unknowns = kN + 6.0 * static_cast<double>(object.size());
    const double rescale = std::sqrt((points - unknowns) / (2.0 * points - unknowns));
    for (Stats* stats : {&all, &clean}) {
      if (stats == &clean && bad) continue;
      for (int i = 0; i < kN; ++i) {
        const double e = got[i] - true_values[i], s = sd.at<double>(i);
        stats->err_ss[i] += e * e;
        stats->sd_sum[i] += s;
        stats->z_ss[i] += (e / s) * (e / s);
        stats->z2_ss[i] += (e / (rescale * s)) * (e / (rescale * s));
      }
      stats->rms_ss += rms * rms;
      stats->corner_ss += trial_corner_ss;
      stats->corners += trial_corners;
      ++stats->trials;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("%d trials of %d views (%d views without a board found), %.1f s\n", all.trials, views,
              missed, seconds);
  for (const Stats* stats : {&all, &clean}) {
    const int n = stats->trials;
    if (n == 0) continue;
    std::printf(
        "\n%s: %d trials\n",
        stats == &all ? "all trials" : "trials whose detections are all within 0.5 px of the truth",
        n);
    std::printf("%-4s %12s %12s %12s %8s %8s\n", "", "truth", "rms_error", "mean_sd", "err/sd",
                "err/sd'");
    for (int i = 0; i < kN; ++i)
      std::printf("%-4s %12.6g %12.4g %12.4g %8.3f %8.3f\n", names[i], true_values[i],
                  std::sqrt(stats->err_ss[i] / n), stats->sd_sum[i] / n,
                  std::sqrt(stats->z_ss[i] / n), std::sqrt(stats->z2_ss[i] / n));
    std::printf("rms reprojection error %.4f px (RMS over trials)\n", std::sqrt(stats->rms_ss / n));
    std::printf("detected corners against the truth: RMS %.4f px over %d corners\n",
                std::sqrt(stats->corner_ss / stats->corners), stats->corners);
  }
  return 0;
}
