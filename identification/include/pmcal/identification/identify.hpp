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
  std::string robust_loss;    ///< "", "huber" or "cauchy"
  double robust_scale = 1.0;  ///< in whitened units (standard deviations)
  int max_iterations = 100;
};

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
Identification identify(const ParameterSet& start, const std::vector<ResidualBlock>& blocks,
                        int poses, const IdentifyOptions& options = {},
                        const Nuisance& nuisance = {},
                        const std::vector<ResidualBlock>* analysis = nullptr);

}  // namespace pmcal
