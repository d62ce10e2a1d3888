// The profile fit: both limb lines of a rod refined together by fitting the profile model
// (profile_model.hpp) to every pixel of the rod's strip, for a sub-pixel edge position
// without the inward bias of gradient-peak edges.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "pmcal/observers/legs/line_fit.hpp"

namespace pmcal::legs {

/// A pixel of a rod's strip: normalised position, across coordinate from the first
/// estimate of the rod's centre line (px, positive toward limb 1), grey level, chunk.
struct StripPixel {
  Eigen::Vector2d x;
  double s = 0.0;
  double a = 0.0;  ///< along the rod (px), from its chunk's mean
  int station = 0;
  double grey = 0.0;
  int chunk = 0;  ///< 0 to chunks - 1: the pixels sharing photometric parameters
};

/// The two limb lines refined by the profile fit.
struct ProfileFit {
  LineFit limb[2];
  Eigen::Matrix4d cov;  ///< of (offset, angle) of limb 1 then limb 2 (normalised units, rad)
  double sigma_px = 0.0, rms = 0.0;
  int pixels = 0;
  std::vector<double> residual;  ///< grey levels, per pixel
};

/// Largest fraction of a strip's pixels at 0 or 255 (8-bit saturation) the fit accepts.
constexpr double kMaxClippedFraction = 0.02;

/// Levenberg-Marquardt on the limb lines (offset and angle of each about its first
/// estimate l1, l2) and the blur (from sigma0, px), the 7 photometric parameters of each
/// chunk eliminated (variable projection: solved exactly, then a Schur complement); first
/// on every 4th pixel, then one step on all. `f` is pixels per normalised unit. nullopt
/// when over kMaxClippedFraction of the pixels are saturated, the model does not hold
/// (sigma > 2 half-widths), the normal equations are singular (no rod: a flat strip),
/// fewer than 10 degrees of freedom are left, or a limb moves more than 1.5 px from its
/// first estimate.
std::optional<ProfileFit> fit_profile(const std::vector<StripPixel>& pixels, int chunks,
                                      const LineFit& l1, const LineFit& l2, double f,
                                      double sigma0);

}  // namespace pmcal::legs
