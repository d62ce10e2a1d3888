#include "pmcal/observers/legs/edge_search.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace pmcal::legs {

float grey_at(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = img.ptr<uchar>(y0);
  const uchar* r1 = img.ptr<uchar>(y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
                            fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

std::optional<EdgeHit> find_edge(const cv::Mat& grey, const Eigen::Vector2d& pixel,
                                 const Eigen::Vector2d& normal, int inward, int outward) {
  float profile[64];
  const int count = inward + outward + 1;
  assert(count <= 64);
  for (int s = 0; s < count; ++s) {
    const Eigen::Vector2d q = pixel + (s - inward) * normal;
    profile[s] = grey_at(grey, q.x(), q.y());
  }
  int best = -1;
  float best_g = static_cast<float>(kMinContrast);
  for (int s = 1; s + 1 < count; ++s) {
    const float g = std::abs(profile[s + 1] - profile[s - 1]) * 0.5f;
    if (g > best_g) {
      best_g = g;
      best = s;
    }
  }
  if (best < 2 || best > count - 3) return std::nullopt;  // at the window's border: not a peak
  const double gm = std::abs(profile[best] - profile[best - 2]) * 0.5;
  const double gp = std::abs(profile[best + 2] - profile[best]) * 0.5;
  const double den = gm - 2.0 * best_g + gp;
  const double offset = den < 0 ? 0.5 * (gm - gp) / den : 0.0;
  return EdgeHit{pixel + (best - inward + offset) * normal, profile[best - 1] > profile[best + 1]};
}

LimbSearch search_limbs(const SceneView& scene, std::size_t self, const cv::Mat& grey,
                        const Eigen::Vector3d h_pred[2], double t0, double t1, int samples) {
  const PredictedRod& rod = scene.rods[self];
  const CameraModel& camera = scene.camera;
  const bool pinhole = camera.distortion.size() == 0 || camera.distortion.isZero(0.0);
  const Eigen::Matrix3d K_inv = camera.K.inverse();
  LimbSearch ls;
  ls.samples = samples;
  ls.usable.assign(2 * static_cast<std::size_t>(samples), 0);
  ls.clear_px.assign(2 * static_cast<std::size_t>(samples), 2 * kSearchPx);
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < samples; ++i) {
      ++ls.total;
      const Station st =
          predict_station(scene, self, station_on_axis(rod, t0, t1, i, samples), h_pred[j]);
      if (!st.in_view) continue;
      ++ls.in_view;
      // A parallel rod beside it does not hide it: whichever of their limbs is found, the
      // direction holds, and a wrong line position shows in the range (observe_legs).
      if (st.clear.non_parallel < 2 * kSearchPx) ls.beside_only_parallel = false;
      if (st.clear.all < kSearchPx + 2 && st.clear.non_parallel >= 2 * kSearchPx)
        ls.parallel_beside = true;
      ls.clear_px[static_cast<std::size_t>(j * samples + i)] = st.clear.all;
      if (st.hidden) continue;
      ++ls.unhidden;
      ls.usable[static_cast<std::size_t>(j * samples + i)] = 1;
      // Along the image normal, outward within the window (and halfway to a rod beside
      // it), inward at most 1.6 half-widths, never to the other limb.
      const Eigen::Vector2d tangent = (st.ahead - st.pixel).normalized();
      Eigen::Vector2d normal(-tangent.y(), tangent.x());
      if (normal.dot(st.pixel - st.centre) < 0) normal = -normal;
      const double half_width = (st.pixel - st.centre).norm();
      const int inward =
          std::max(2, std::min(static_cast<int>(kSearchPx), static_cast<int>(1.6 * half_width)));
      const int outward = static_cast<int>(std::min(kSearchPx, 0.5 * st.clear.non_parallel));
      const std::optional<EdgeHit> hit = find_edge(grey, st.pixel, normal, inward, outward);
      if (!hit) continue;
      ls.edges[j].push_back(pinhole
                                ? Eigen::Vector2d((K_inv * hit->pixel.homogeneous()).hnormalized())
                                : camera.normalised(hit->pixel));
      ls.brighter_inside += hit->brighter_inside ? 1 : -1;
      ls.edge_pixels.push_back(hit->pixel);
    }
  }
  return ls;
}

}  // namespace pmcal::legs
