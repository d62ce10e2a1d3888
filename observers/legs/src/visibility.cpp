#include "pmcal/observers/legs/visibility.hpp"

#include <algorithm>
#include <cmath>

namespace pmcal::legs {

RodView rod_view(const PredictedRod& rod, double& t0, double& t1) {
  if (rod.A.z() < kMinDepth && rod.B.z() < kMinDepth) return RodView::kBehindCamera;
  const Eigen::Vector3d p0 = rod.A - rod.A.dot(rod.u) * rod.u;
  if (p0.norm() < 2.0 * rod.r) return RodView::kEndOn;
  t0 = std::max(kEndMargin * rod.L, 3.0 * rod.r);
  t1 = rod.L - t0;
  return t1 <= t0 ? RodView::kTooShort : RodView::kSearchable;
}

double ray_segment_distance(const Eigen::Vector3d& v, const Eigen::Vector3d& A,
                            const Eigen::Vector3d& u, double L, double& t_hit) {
  const double b = v.dot(u), d = v.dot(A), e = u.dot(A);
  const double den = 1.0 - b * b;
  double s = den > 1e-12 ? (b * d - e) / den : 0.0;
  s = std::clamp(s, 0.0, L);
  const Eigen::Vector3d q = A + s * u;
  t_hit = std::max(0.0, v.dot(q));
  return (q - t_hit * v).norm();
}

Clearance clearance(const SceneView& scene, std::size_t self, const Eigen::Vector3d& v) {
  Clearance c;
  const PredictedRod& rod = scene.rods[self];
  for (std::size_t m = 0; m < scene.rods.size(); ++m) {
    if (m == self) continue;
    const PredictedRod& other = scene.rods[m];
    double t_hit = 0.0;
    const double gap = ray_segment_distance(v, other.A, other.u, other.L, t_hit) - other.r;
    const double gap_px = gap * scene.f / std::max(t_hit, kMinDepth);
    c.all = std::min(c.all, gap_px);
    if (std::abs(other.u.dot(rod.u)) < kParallelCos) c.non_parallel = std::min(c.non_parallel, gap_px);
  }
  return c;
}

bool board_hides(const SceneView& scene, const Eigen::Vector3d& v, double depth, double margin) {
  const Eigen::Vector3d v_T = scene.X_CT.linear().transpose() * v,
                        o_T = scene.X_CT.inverse().translation();
  if (!(std::abs(v_T.z()) > 1e-9)) return false;
  const double s = -o_T.z() / v_T.z();
  const Eigen::Vector3d hit = o_T + s * v_T;
  const double mt = margin * s / depth;
  return s > 0 && hit.x() > scene.board_min.x() - mt && hit.x() < scene.board_max.x() + mt &&
         hit.y() > scene.board_min.y() - mt && hit.y() < scene.board_max.y() + mt;
}

Station predict_station(const SceneView& scene, std::size_t self, const Eigen::Vector3d& axis,
                        const Eigen::Vector3d& h_j) {
  Station st;
  const PredictedRod& rod = scene.rods[self];
  const Eigen::Vector3d P = axis - rod.r * h_j;  // on limb j: h_j . P = 0
  if (P.z() < kMinDepth) return st;
  const auto pixel = scene.camera.project(P);
  const auto centre = scene.camera.project(axis);
  const auto ahead = scene.camera.project(P + 1e-3 * rod.u);
  if (!pixel || !centre || !ahead) return st;
  const double border = kSearchPx + 2.0;
  if (pixel->x() < border || pixel->y() < border ||
      pixel->x() > scene.camera.width - 1 - border || pixel->y() > scene.camera.height - 1 - border)
    return st;
  st.in_view = true;
  st.pixel = *pixel;
  st.centre = *centre;
  st.ahead = *ahead;
  const double depth = P.norm();
  const Eigen::Vector3d v = P / depth;
  st.clear = clearance(scene, self, v);
  st.hidden = st.clear.non_parallel < kMinClearPx ||
              board_hides(scene, v, depth, (kSearchPx + 1.0) * depth / scene.f);
  return st;
}

}  // namespace pmcal::legs
