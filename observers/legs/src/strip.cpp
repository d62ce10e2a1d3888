#include "pmcal/observers/legs/strip.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace pmcal::legs {

namespace {

/// The strip's pixels at station i: its limbs' pixels e_px[0], e_px[1], `beyond` px of
/// background beyond each, `band` px either side along.
void add_station_pixels(const SceneView& scene, const cv::Mat& grey, const LineFit fits[2], int i,
                        const Eigen::Vector2d e_px[2], const double beyond[2], double band,
                        double spacing_px, std::vector<StripPixel>& strip,
                        std::vector<int>& chunk_count, std::vector<double>& chunk_along) {
  const CameraModel& camera = scene.camera;
  const double f = scene.f;
  const bool pinhole = camera.distortion.size() == 0 || camera.distortion.isZero(0.0);
  const Eigen::Matrix3d K_inv = camera.K.inverse();
  const Eigen::Vector2d centre = 0.5 * (e_px[0] + e_px[1]);
  const double width = (e_px[0] - e_px[1]).norm();
  const Eigen::Vector2d across = (e_px[0] - e_px[1]) / width;
  const Eigen::Vector2d along(-across.y(), across.x());
  const double half = 0.5 * width + kStripMarginPx;
  const int x0 = std::max(0, static_cast<int>(std::floor(centre.x() - half - band)));
  const int x1 = std::min(camera.width - 1, static_cast<int>(std::ceil(centre.x() + half + band)));
  const int y0 = std::max(0, static_cast<int>(std::floor(centre.y() - half - band)));
  const int y1 = std::min(camera.height - 1, static_cast<int>(std::ceil(centre.y() + half + band)));
  const double lo = -0.5 * width - beyond[1], hi = 0.5 * width + beyond[0];
  for (int y = y0; y <= y1; ++y) {
    const uchar* row = grey.ptr<uchar>(y);
    // The columns where the band along and the span across meet this row (a pixel
    // wider: the test below decides).
    double from = x0, to = x1;
    const double dy = y - centre.y();
    const auto narrow = [&](double slope, double offset, double min, double max) {
      if (std::abs(slope) < 1e-6) return;
      double p = centre.x() + (min - offset) / slope, q = centre.x() + (max - offset) / slope;
      if (p > q) std::swap(p, q);
      from = std::max(from, p - 1.0);
      to = std::min(to, q + 1.0);
    };
    narrow(along.x(), along.y() * dy, -band, band);
    narrow(across.x(), across.y() * dy, lo, hi);
    if (from > to) continue;
    const int xa = static_cast<int>(std::floor(from)), xb = static_cast<int>(std::ceil(to));
    for (int x = xa; x <= xb; ++x) {
      const Eigen::Vector2d d(x - centre.x(), y - centre.y());
      const double a = along.dot(d);
      const double c_across = across.dot(d);  // toward limb 0
      if (a < -band || a >= band || c_across > 0.5 * width + beyond[0] ||
          c_across < -0.5 * width - beyond[1])
        continue;
      StripPixel px;
      px.x = pinhole ? Eigen::Vector2d(K_inv(0, 0) * x + K_inv(0, 1) * y + K_inv(0, 2),
                                       K_inv(1, 1) * y + K_inv(1, 2))
                     : camera.normalised(Eigen::Vector2d(x, y));
      const double d1 = -f * (fits[0].n.dot(px.x) - fits[0].rho);
      const double d2 = -f * (fits[1].n.dot(px.x) - fits[1].rho);
      px.s = 0.5 * (d1 - d2);
      px.a = i * spacing_px + a;
      px.grey = row[x];
      px.chunk = i / kStationsPerChunk;
      px.station = i;
      ++chunk_count[static_cast<std::size_t>(px.chunk)];
      chunk_along[static_cast<std::size_t>(px.chunk)] += px.a;
      strip.push_back(px);
    }
  }
}

}  // namespace

std::vector<StripPixel> collect_strip(const SceneView& scene, std::size_t self, const cv::Mat& grey,
                                      const Eigen::Vector3d h_pred[2], double t0, double t1,
                                      const LimbSearch& ls, const LineFit fits[2],
                                      double spacing_px, int& chunks) {
  const PredictedRod& rod = scene.rods[self];
  const int samples = ls.samples;
  std::vector<StripPixel> strip;
  std::vector<int> chunk_count((samples + kStationsPerChunk - 1) / kStationsPerChunk, 0);
  std::vector<double> chunk_along(chunk_count.size(), 0.0);
  for (int i = 0; i < samples; ++i) {
    if (!ls.usable[static_cast<std::size_t>(i)] || !ls.usable[static_cast<std::size_t>(samples + i)])
      continue;
    const Eigen::Vector3d axis = station_on_axis(rod, t0, t1, i, samples);
    Eigen::Vector2d e_px[2];
    bool ok = true;
    for (int j = 0; j < 2 && ok; ++j) {
      const Eigen::Vector3d P = axis - rod.r * h_pred[j];
      Eigen::Vector2d x = P.head<2>() / P.z();
      x -= (fits[j].n.dot(x) - fits[j].rho) * fits[j].n;  // onto the fitted limb
      e_px[j] = scene.camera.pixel(x);
      ok = e_px[j].allFinite();
    }
    if (!ok) continue;
    if (!((e_px[0] - e_px[1]).norm() > 0.5)) continue;
    // Background beyond each limb, halfway to a rod beside it at most.
    const double beyond[2] = {
        std::min(kStripMarginPx, 0.5 * ls.clear_px[static_cast<std::size_t>(i)]),
        std::min(kStripMarginPx, 0.5 * ls.clear_px[static_cast<std::size_t>(samples + i)])};
    add_station_pixels(scene, grey, fits, i, e_px, beyond, 0.5 * spacing_px, spacing_px, strip,
                       chunk_count, chunk_along);
  }
  // Chunks with too few pixels are left out; the others numbered from 0.
  std::vector<int> chunk_id(chunk_count.size(), -1);
  chunks = 0;
  for (std::size_t k = 0; k < chunk_count.size(); ++k)
    if (chunk_count[k] >= kMinChunkPixels) chunk_id[k] = chunks++;
  // `a` from its chunk's mean.
  std::size_t kept = 0;
  for (const StripPixel& px : strip) {
    const auto k = static_cast<std::size_t>(px.chunk);
    if (chunk_id[k] < 0) continue;
    StripPixel& q = strip[kept++];
    q = px;
    q.a -= chunk_along[k] / chunk_count[k];
    q.chunk = chunk_id[k];
  }
  strip.resize(kept);
  return strip;
}

namespace {

/// Leaves out the stations whose mean square residual exceeds 3 times the median
/// station's, then the chunks left with too few pixels; whether any was left out.
bool drop_unexplained(std::vector<StripPixel>& strip, const std::vector<double>& residual,
                      int chunks, int samples) {
  std::vector<double> ss(static_cast<std::size_t>(samples), 0.0);
  std::vector<int> n(static_cast<std::size_t>(samples), 0);
  for (std::size_t i = 0; i < strip.size(); ++i) {
    ss[static_cast<std::size_t>(strip[i].station)] += std::pow(residual[i], 2);
    ++n[static_cast<std::size_t>(strip[i].station)];
  }
  std::vector<double> ms;
  for (int i = 0; i < samples; ++i)
    if (n[static_cast<std::size_t>(i)] > 0)
      ms.push_back(ss[static_cast<std::size_t>(i)] / n[static_cast<std::size_t>(i)]);
  std::vector<double> sorted = ms;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                   sorted.end());
  const double limit = 3.0 * sorted[sorted.size() / 2];
  const std::size_t before = strip.size();
  std::erase_if(strip, [&](const StripPixel& px) {
    const auto i = static_cast<std::size_t>(px.station);
    return ss[i] / n[i] > limit;
  });
  if (strip.size() == before) return false;
  std::vector<int> left(static_cast<std::size_t>(chunks), 0);
  for (const StripPixel& px : strip) ++left[static_cast<std::size_t>(px.chunk)];
  std::erase_if(strip, [&](const StripPixel& px) {
    return left[static_cast<std::size_t>(px.chunk)] < kMinChunkPixels;
  });
  return true;
}

}  // namespace

bool refine_limbs(std::vector<StripPixel> strip, int chunks, int samples, double spacing_px,
                  double f, LineFit fits[2], Eigen::Matrix4d& cov_lines, double& sigma_px) {
  std::optional<ProfileFit> profile =
      chunks > 0 ? fit_profile(strip, chunks, fits[0], fits[1], f, sigma_px) : std::nullopt;
  if (profile && drop_unexplained(strip, profile->residual, chunks, samples))
    profile = strip.empty() ? std::nullopt
                            : fit_profile(strip, chunks, fits[0], fits[1], f, sigma_px);
  if (!profile) return false;
  sigma_px = profile->sigma_px;  // the next rod's start: the optics are the same
  fits[0] = profile->limb[0];
  fits[1] = profile->limb[1];
  // Plus the model's bias floor, independent at the two ends of each limb (px):
  // b^2 / 2 on the offset at the centre, 2 b^2 / length^2 on the angle.
  int first = samples, last = -1;
  for (const StripPixel& px : strip) {
    first = std::min(first, px.station);
    last = std::max(last, px.station);
  }
  const double length = std::max(1.0, (last - first + 1) * spacing_px);  // px
  // Measured to grow with the blur (the limbs' light mixes): 0.02 px up to sigma 0.75 px,
  // as sigma^3 beyond. Most rods' errors are half that (bench_vision_accuracy: error / sd
  // 0.4 to 0.9), but with 0.01 px a few rods land 5 to 6 sd off (test_observers).
  const double b2 =
      std::pow(kProfileBiasPx * std::max(1.0, std::pow(profile->sigma_px / 0.75, 3)), 2);
  cov_lines = profile->cov;
  for (const int j : {0, 2}) {
    cov_lines(j, j) += 0.5 * b2 / (f * f);
    cov_lines(j + 1, j + 1) += 2.0 * b2 / (length * length);
  }
  return true;
}

}  // namespace pmcal::legs
