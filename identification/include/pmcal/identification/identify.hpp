// Identification of a geometry from whitened residual blocks: the identifiable
// set found numerically at the start point, then Levenberg-Marquardt (Ceres) on
// its base parameters, and the covariance of the result.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pmcal/identification/identifiability.hpp"
#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/parameters.hpp"

namespace pmcal {

/// One block of whitened residuals r(xi, nu) (unit covariance) and, when asked,
/// its Jacobians over all of xi and over the nuisance unknowns nu (a camera pose,
/// a board offset: estimated alongside the geometry, reported apart). A block is
/// one image's contribution.
using ResidualBlock = std::function<Eigen::VectorXd(
    const Eigen::VectorXd& xi, const Eigen::VectorXd& nu, Eigen::MatrixXd* dr_dxi,
    Eigen::MatrixXd* dr_dnu)>;

/// Unknowns other than the geometry, with their start values.
struct Nuisance {
  std::vector<std::string> names;
  Eigen::VectorXd values;
};

struct IdentifyOptions {
  std::string robust_loss;    ///< "", "huber" or "cauchy": on every block
  double robust_scale = 1.0;  ///< in whitened units (standard deviations)
  /// A loss on each block of the groups marked `robust` only (each rod of a legs term
  /// mixed with board terms): "", "huber" or "cauchy", and its scale.
  std::string group_loss;
  double group_loss_scale = 3.0;
  /// Mixtures (calibrate.hpp): a leg group whose variance factor fails the chi-square
  /// test at 1 % and exceeds the board groups' is down-weighted by it (its residuals
  /// divided by sqrt(factor)) and the problem solved again.
  bool consistency = true;
  /// Scale the covariance by the variance factor (sd by its square root).
  bool scale_sd = false;
  int max_iterations = 100;
};

/// A range of blocks from one error term, for per-term figures and weights.
struct BlockGroup {
  std::string name;  ///< the term's: ikm, legs, jacobian, ...
  std::size_t first = 0, count = 0;
  bool robust = false;  ///< IdentifyOptions::group_loss on each of its blocks
  double weight = 1.0;  ///< residuals multiplied by it (a consistency down-weighting)
  std::vector<std::string> labels;  ///< per block (e.g. "image 'a.png' rod 3"), or empty
};

/// One group's figures at the solution, from its unweighted residuals.
struct GroupFit {
  std::string name;
  int blocks = 0, residuals = 0;
  double chi2 = 0;             ///< sum of squared whitened residuals, unweighted
  double redundancy = 0;       ///< its share of the degrees of freedom (sum of 1 - hat diagonal)
  double variance_factor = 0;  ///< chi2 / redundancy
  double weight = 1.0;         ///< as in BlockGroup
  std::vector<std::string> downweighted;  ///< its blocks the loss down-weighted (labels)
};

/// Whether a chi-square of `dof` degrees of freedom exceeds its upper 1 % point
/// (Wilson-Hilferty), or falls below its lower one.
bool chi_square_high(double chi2, double dof);
bool chi_square_low(double chi2, double dof);

struct IdentifiedCombination {
  Combination combination;
  double value = 0, sd = 0;
};

struct Identification {
  ParameterSet geometry;                  ///< the start geometry with its base parameters identified
  IdentifiabilityReport identifiability;  ///< at the start geometry
  std::vector<std::size_t> estimated;     ///< indices into xi of the base parameters
  Eigen::MatrixXd covariance;             ///< of `estimated`: (A^T A)^-1 at the solution
  Nuisance nuisance;                      ///< at the solution
  std::vector<std::size_t> estimated_nuisance;  ///< indices into nuisance the data determine
  std::vector<IdentifiedCombination> combinations;
  int residuals = 0;
  double initial_cost = 0, final_cost = 0;  ///< 1/2 sum of squared whitened residuals
  double variance_factor = 0;  ///< 2 cost / (residuals - estimated): about 1 if the noise model is right
  std::vector<int> downweighted;  ///< blocks the robust loss down-weighted
  std::vector<GroupFit> groups;   ///< per group, when identify() was given groups
  /// Variance factors far from 1 (outside [0.5, 2]), naming the group responsible, and
  /// the consistency down-weightings applied.
  std::vector<std::string> warnings;
  bool sd_scaled = false;  ///< the covariance was scaled by the variance factor
  std::vector<std::string> at_bounds;  ///< parameters that ended on a physical bound
  std::string solver_report;

  Eigen::VectorXd standard_deviations() const { return covariance.diagonal().cwiseSqrt(); }
  Eigen::MatrixXd correlation() const;
};

/// Stacks every block's Jacobian over the free parameters of `geometry` (and, in
/// `A_nu`, over the nuisance unknowns).
Eigen::MatrixXd stacked_jacobian(const std::vector<ResidualBlock>& blocks,
                                 const ParameterSet& geometry, const Eigen::VectorXd& nu = {},
                                 Eigen::VectorXd* residuals = nullptr,
                                 Eigen::MatrixXd* A_nu = nullptr);

/// The identifiability of `geometry`'s free parameters from `blocks`, with the
/// nuisance unknowns projected out.
IdentifiabilityReport analyse_blocks(const std::vector<ResidualBlock>& blocks,
                                     const ParameterSet& geometry, int poses,
                                     const Nuisance& nuisance = {});

/// Identifies `start`'s free parameters (and the nuisance unknowns the data
/// determine) from `blocks`, recorded at `poses` poses. The identifiable set is
/// found on `analysis` (the same blocks built on predicted_samples(), where model
/// and data agree; by default `blocks` themselves).
/// `groups`, if given, partition `blocks` (one per term): per-group figures, losses and weights.
Identification identify(const ParameterSet& start, const std::vector<ResidualBlock>& blocks,
                        int poses, const IdentifyOptions& options = {},
                        const Nuisance& nuisance = {},
                        const std::vector<ResidualBlock>* analysis = nullptr,
                        const std::vector<BlockGroup>* groups = nullptr);

}  // namespace pmcal
