// The edge search along the predicted limbs: at each station, the grey profile along the
// limb's image normal and its sub-pixel gradient peak.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "pmcal/observers/legs/visibility.hpp"

namespace pmcal::legs {

constexpr double kMinContrast = 4.0;  ///< grey levels per px, smallest accepted edge gradient

/// Bilinear grey level of an 8-bit image at (x, y); (x, y) and (x + 1, y + 1) inside it.
float grey_at(const cv::Mat& grey, double x, double y);

/// An edge found across a limb.
struct EdgeHit {
  Eigen::Vector2d pixel;  ///< where the gradient peaks, sub-pixel
  bool brighter_inside = false;  ///< the grey level falls from the inside outward
};

/// The edge on the segment `pixel` + s `normal`, s in [-inward, outward] (px, normal unit,
/// pointing out of the rod): the largest central difference of at least kMinContrast,
/// refined by a parabola; nullopt when there is none, or at the segment's ends (no peak).
/// The segment must lie in the image, one pixel from its border; inward + outward < 63.
std::optional<EdgeHit> find_edge(const cv::Mat& grey, const Eigen::Vector2d& pixel,
                                 const Eigen::Vector2d& normal, int inward, int outward);

/// A gradient peak on a searched segment: the edge, its offset s along the normal from the
/// segment's origin (px, outward positive) and its gradient (grey levels per px).
struct EdgeCandidate {
  EdgeHit hit;
  double s = 0.0;
  double strength = 0.0;
};

/// Gradient direction of a limb's edge: within this angle (rad) of the limb's normal.
constexpr double kMaxEdgeAngle = 0.6;
/// Peaks weaker than this fraction of the segment's strongest are not candidates.
constexpr double kMinRelativeStrength = 0.25;

/// Every gradient peak on the segment of find_edge (local maxima of at least kMinContrast
/// and kMinRelativeStrength of the strongest, not at the segment's ends, sub-pixel), whose
/// image gradient is within kMaxEdgeAngle of `normal`.
std::vector<EdgeCandidate> find_edges(const cv::Mat& grey, const Eigen::Vector2d& pixel,
                                      const Eigen::Vector2d& normal, int inward, int outward);

/// Limb pairing: the edges found at one station on both limbs must have the rod's
/// polarity on both sides and lie the predicted apparent width apart, within
/// max(kPairTolPx, kPairTolFraction of the width).
constexpr double kPairTolPx = 1.5;
constexpr double kPairTolFraction = 0.15;

/// What the edge search found along both limbs of one rod, at `samples` stations each
/// (index j * samples + i for limb j, station i).
struct LimbSearch {
  int samples = 0;
  int total = 0, in_view = 0, unhidden = 0;  ///< stations: all, in view, in view and not hidden
  std::vector<char> usable;       ///< in view and not hidden
  std::vector<double> clear_px;   ///< predicted clear distance to the nearest other rod, px
  std::vector<Eigen::Vector2d> edges[2];  ///< per limb, normalised coordinates
  std::vector<Eigen::Vector2d> edge_pixels;
  int brighter_inside = 0;  ///< edges with the rod side brighter, minus those darker
  /// Whether every rod within reach of the edge search is parallel to this one (the
  /// other rod of a parallelogram): any two of their limb planes then meet along u.
  bool beside_only_parallel = true;
  bool parallel_beside = false;  ///< a parallel rod within reach at some station
};

/// Station i of `samples` on the rod's axis, between t0 and t1 from A.
inline Eigen::Vector3d station_on_axis(const PredictedRod& rod, double t0, double t1, int i,
                                       int samples) {
  return rod.A + (t0 + (t1 - t0) * (i + 0.5) / samples) * rod.u;
}

/// Searches both limbs of scene.rods[self] (limb planes h_pred) for edges: outward at most
/// kSearchPx and halfway to a non-parallel rod beside it, inward at most 1.6 half-widths.
/// Where both limbs are searched at a station, the pair of edges of one polarity whose
/// width is nearest the predicted one, within the pairing tolerance, is preferred; without
/// one, and where one limb only is searched, the strongest edge of each.
LimbSearch search_limbs(const SceneView& scene, std::size_t self, const cv::Mat& grey,
                        const Eigen::Vector3d h_pred[2], double t0, double t1, int samples);

}  // namespace pmcal::legs
