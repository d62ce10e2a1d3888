// Robust lines through a limb's edge points, in normalised image coordinates.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace pmcal::legs {

constexpr int kMinEdgePoints = 8;  ///< per limb, after outlier rejection
/// Floor (px) for the edge-localisation bias of gradient-peak edges, which residuals
/// cannot show: added to the line offset's variance.
constexpr double kEdgeBiasPx = 0.15;

/// A line n . x = rho in normalised coordinates (n unit), fitted to points.
struct LineFit {
  Eigen::Vector2d n, centre;
  double rho = 0.0;
  double var_offset = 0.0;  ///< of the line's normal offset at `centre`
  double var_angle = 0.0;   ///< of its angle
  std::vector<Eigen::Vector2d> inliers;
  double span = 0.0;  ///< extent of the inliers along the line, px
};

/// Weighted total least squares: the centroid `centre` and the unit normal `n` of the
/// line through x, signed as `n` was on entry.
void total_least_squares(const std::vector<Eigen::Vector2d>& x, const std::vector<double>& w,
                         Eigen::Vector2d& n, Eigen::Vector2d& centre);

/// Robust fit (Huber IRLS, then 3-sigma inliers) of the points within `gate` of the
/// predicted line n . x = rho; `px` is pixels per normalised unit. nullopt with fewer than
/// kMinEdgePoints points or inliers.
std::optional<LineFit> fit_line(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d n,
                                double rho, double gate, double px);

}  // namespace pmcal::legs
