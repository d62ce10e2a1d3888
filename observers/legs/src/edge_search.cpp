#include "pmcal/observers/legs/edge_search.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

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

std::vector<EdgeCandidate> find_edges(const cv::Mat& grey, const Eigen::Vector2d& pixel,
                                      const Eigen::Vector2d& normal, int inward, int outward) {
  float profile[64], g[64];
  const int count = inward + outward + 1;
  assert(count <= 64);
  for (int s = 0; s < count; ++s) {
    const Eigen::Vector2d q = pixel + (s - inward) * normal;
    profile[s] = grey_at(grey, q.x(), q.y());
  }
  float strongest = 0.0f;
  for (int s = 1; s + 1 < count; ++s) {
    g[s] = std::abs(profile[s + 1] - profile[s - 1]) * 0.5f;
    strongest = std::max(strongest, g[s]);
  }
  const double floor = std::max(kMinContrast, kMinRelativeStrength * strongest);
  const Eigen::Vector2d tangent(-normal.y(), normal.x());
  const double tan_max = std::tan(kMaxEdgeAngle);
  std::vector<EdgeCandidate> found;
  for (int s = 2; s + 2 < count; ++s) {
    if (!(g[s] > floor && g[s] >= g[s - 1] && g[s] > g[s + 1])) continue;
    const double den = g[s - 1] - 2.0 * g[s] + g[s + 1];
    const double offset = den < 0 ? 0.5 * (g[s - 1] - g[s + 1]) / den : 0.0;
    const Eigen::Vector2d at = pixel + (s - inward + offset) * normal;
    // The image gradient there: across the limb, not along it.
    const Eigen::Vector2d a = at + tangent, b = at - tangent;
    if (a.x() < 0 || b.x() < 0 || a.y() < 0 || b.y() < 0 || a.x() >= grey.cols - 1 ||
        b.x() >= grey.cols - 1 || a.y() >= grey.rows - 1 || b.y() >= grey.rows - 1)
      continue;
    const double g_along = 0.5 * (grey_at(grey, a.x(), a.y()) - grey_at(grey, b.x(), b.y()));
    if (std::abs(g_along) > tan_max * g[s]) continue;
    found.push_back({{at, profile[s - 1] > profile[s + 1]}, s - inward + offset, g[s]});
  }
  return found;
}

namespace {

/// The station's edges on limbs 0 and 1 (either empty when its limb is not searched):
/// indices of the edges kept, or -1. Both limbs searched: the pair of one polarity whose
/// width is nearest the predicted `width_px` within the tolerance, else (no such pair:
/// the rod's edges shifted by shading, or one of them too faint) the strongest of each.
std::pair<int, int> pick_pair(const std::vector<EdgeCandidate> c[2], const bool searched[2],
                              double width_px) {
  const auto strongest = [](const std::vector<EdgeCandidate>& v) {
    int best = -1;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (best < 0 || v[i].strength > v[static_cast<std::size_t>(best)].strength)
        best = static_cast<int>(i);
    return best;
  };
  if (!searched[0] || !searched[1])
    return {searched[0] ? strongest(c[0]) : -1, searched[1] ? strongest(c[1]) : -1};
  const double tol = std::max(kPairTolPx, kPairTolFraction * width_px);
  std::pair<int, int> best{-1, -1};
  double best_error = tol;
  for (std::size_t a = 0; a < c[0].size(); ++a)
    for (std::size_t b = 0; b < c[1].size(); ++b) {
      if (c[0][a].hit.brighter_inside != c[1][b].hit.brighter_inside) continue;
      // Outward offsets on both sides: the measured width minus the predicted one.
      const double error = std::abs(c[0][a].s + c[1][b].s);
      if (error < best_error) {
        best_error = error;
        best = {static_cast<int>(a), static_cast<int>(b)};
      }
    }
  if (best.first < 0) return {strongest(c[0]), strongest(c[1])};
  return best;
}

}  // namespace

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
  for (int i = 0; i < samples; ++i) {
    std::vector<EdgeCandidate> candidates[2];
    bool searched[2] = {false, false};
    Eigen::Vector2d pixel[2];
    for (int j = 0; j < 2; ++j) {
      ++ls.total;
      const Station st =
          predict_station(scene, self, station_on_axis(rod, t0, t1, i, samples), h_pred[j]);
      pixel[j] = st.pixel;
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
      candidates[j] = find_edges(grey, st.pixel, normal, inward, outward);
      searched[j] = true;
    }
    const auto [a, b] = pick_pair(candidates, searched, (pixel[0] - pixel[1]).norm());
    for (int j = 0; j < 2; ++j) {
      const int pick = j == 0 ? a : b;
      if (pick < 0) continue;
      const EdgeHit& hit = candidates[j][static_cast<std::size_t>(pick)].hit;
      ls.edges[j].push_back(pinhole
                                ? Eigen::Vector2d((K_inv * hit.pixel.homogeneous()).hnormalized())
                                : camera.normalised(hit.pixel));
      ls.brighter_inside += hit.brighter_inside ? 1 : -1;
      ls.edge_pixels.push_back(hit.pixel);
    }
  }
  return ls;
}

}  // namespace pmcal::legs
