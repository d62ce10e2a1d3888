// The rod's strip: the pixels between and just beyond its two limbs that the profile fit
// reads, and the limb lines refined by that fit with their covariance.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "pmcal/observers/legs/edge_search.hpp"
#include "pmcal/observers/legs/line_fit.hpp"
#include "pmcal/observers/legs/profile_fit.hpp"
#include "pmcal/observers/legs/visibility.hpp"

namespace pmcal::legs {

constexpr double kStripMarginPx = 5.0;  ///< of background beyond each limb in the profile fit
constexpr int kStationsPerChunk = 12;   ///< stations (48 px) sharing photometric parameters
constexpr int kMinChunkPixels = 60;
/// Floor (px) of the profile fit's limb bias at each end of each limb, which residuals
/// cannot show. 0.02 gave lines chi-square/4 of 0.12-0.25 (mean) on the plain renderer;
/// 0.01 gives 0.3-0.9 but a rod of test_observers 4 sd off, 0.004 0.9-3.8 with medians
/// 0.2-0.6: the errors are heavy-tailed
/// (docs/observers.md).
constexpr double kProfileBiasPx = 0.02;

/// The strip of scene.rods[self] at the stations where neither limb is hidden (ls.usable):
/// pixels within half a station spacing (`spacing_px`) along, and from kStripMarginPx
/// beyond each limb (the limbs `fits`; at most halfway to a rod beside it) across.
/// Chunks of kStationsPerChunk stations with fewer than kMinChunkPixels pixels are left
/// out, the others numbered 0 to `chunks` - 1; `a` from each chunk's mean.
std::vector<StripPixel> collect_strip(const SceneView& scene, std::size_t self, const cv::Mat& grey,
                                      const Eigen::Vector3d h_pred[2], double t0, double t1,
                                      const LimbSearch& ls, const LineFit fits[2],
                                      double spacing_px, int& chunks);

/// The profile fit on `strip`; stations that the model does not explain (mean square
/// residual over 3 times the median station's: a joint, a shadow, an unpredicted
/// occluder) left out and the fit run again. On success, `fits` become the fitted limbs,
/// `cov_lines` their covariance with the bias floor (kProfileBiasPx, growing as sigma^3
/// beyond 0.75 px) at each end, `sigma_px` the blur found; true. Else all unchanged.
bool refine_limbs(std::vector<StripPixel> strip, int chunks, int samples, double spacing_px,
                  double f, LineFit fits[2], Eigen::Matrix4d& cov_lines, double& sigma_px);

}  // namespace pmcal::legs
