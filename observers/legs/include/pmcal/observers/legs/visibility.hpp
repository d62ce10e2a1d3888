// Visibility and occlusion prediction: which parts of a rod's limbs the camera can search,
// from the predicted rods and board (nominal geometry, approximate camera pose). Points
// and directions in the camera frame C.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "pmcal/vision/camera.hpp"

namespace pmcal::legs {

constexpr double kMinDepth = 0.05;   ///< m: parts nearer the camera plane are not searched
constexpr double kSearchPx = 6.0;    ///< half-window of the edge search along the normal, px
constexpr double kEndMargin = 0.08;  ///< of the rod length, skipped at each end (joints)
/// A limb with a non-parallel rod nearer than this (px, predicted) is hidden.
constexpr double kMinClearPx = 1.5;
constexpr double kParallelCos = 1.0 - 1e-9;  ///< |cos| of the angle between parallel rods

/// A rod as predicted in C: the cylinder of radius r on the segment A -> B.
struct PredictedRod {
  Eigen::Vector3d A, B, u;  ///< u = (B - A) / L
  double L = 0.0, r = 0.0;
};

/// What the camera sees of the rods and the board.
struct SceneView {
  CameraModel camera;
  double f = 0.0;  ///< px per normalised unit, (fx + fy) / 2
  std::vector<PredictedRod> rods;
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();  ///< board frame T in C
  Eigen::Vector2d board_min = Eigen::Vector2d::Zero();      ///< the board's extent in T (x, y)
  Eigen::Vector2d board_max = Eigen::Vector2d::Zero();
};

/// Why a rod is not searched at all.
enum class RodView { kSearchable, kBehindCamera, kEndOn, kTooShort };

/// Both ends nearer than kMinDepth: behind; its axis within 2 r of C: end on; shorter
/// than its end margins (kEndMargin L or 3 r at each end, returned in t0 and L - t1).
RodView rod_view(const PredictedRod& rod, double& t0, double& t1);

/// Distance from the ray t v (t > 0, v unit) to the segment A + s u, s in [0, L];
/// `t_hit` is the ray parameter of the nearest point.
double ray_segment_distance(const Eigen::Vector3d& v, const Eigen::Vector3d& A,
                            const Eigen::Vector3d& u, double L, double& t_hit);

/// Clear distance (px, at the other rod's range, capped at 2 kSearchPx) from the ray v to
/// the surface of the nearest other rod: any rod, and any rod not parallel to rods[self].
struct Clearance {
  double all = 2 * kSearchPx;
  double non_parallel = 2 * kSearchPx;
};
Clearance clearance(const SceneView& scene, std::size_t self, const Eigen::Vector3d& v);

/// Whether the ray v (unit) meets the board, widened by `margin` (m at range `depth`
/// along the ray; in proportion at the board's range): the board hides what is behind
/// it and brings edges of its own to what is in front.
bool board_hides(const SceneView& scene, const Eigen::Vector3d& v, double depth, double margin);

/// A station: the point P on limb j of rods[self], its pixel, the axis point's, a point
/// 1 mm further along the rod's, and what lies near its ray.
struct Station {
  bool in_view = false;  ///< in front, projected, kSearchPx + 2 px inside the frame
  bool hidden = false;   ///< a non-parallel rod within kMinClearPx, or the board in front
  Eigen::Vector2d pixel, centre, ahead;
  Clearance clear;
};
Station predict_station(const SceneView& scene, std::size_t self, const Eigen::Vector3d& axis,
                        const Eigen::Vector3d& h_j);

}  // namespace pmcal::legs
