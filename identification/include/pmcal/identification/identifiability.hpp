// Numerical identifiability of a calibration: which combinations of the free
// parameters a method and a pose set determine (base parameters), which
// directions they cannot see, and how well (observability indices).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace pmcal {

/// A linear combination of parameters, sum_j coefficient_j * parameter_j.
struct Combination {
  std::vector<std::pair<std::string, double>> terms;
  /// Readable form, e.g. "H - D" or "q02 - 2*S".
  std::string text() const;
  /// Coefficients over `names` (zero for names not in the combination).
  Eigen::VectorXd vector(const std::vector<std::string>& names) const;
};

/// Observability indices of the identification Jacobian's singular values
/// sigma_1 >= ... >= sigma_r over N poses (Sun and Hollerbach 2008 survey them):
/// O1 = (prod sigma)^(1/r) / sqrt(N) (Borm and Menq), O2 = sigma_r / sigma_1 (the
/// inverse condition number), O3 = sigma_r, O4 = sigma_r^2 / sigma_1 (noise amplification).
struct ObservabilityIndices {
  double O1 = 0, O2 = 0, O3 = 0, O4 = 0;
};

struct IdentifiabilityReport {
  std::vector<std::string> parameters;  ///< the free parameters analysed, in order
  Eigen::VectorXd singular_values;      ///< of the (nuisance-free) Jacobian, descending
  int rank = 0;
  /// Indices into `parameters` of the base parameters: one per identifiable combination.
  std::vector<std::size_t> base;
  /// One per base parameter: the base parameter plus its dependent parameters.
  std::vector<Combination> identifiable;
  /// A basis of the directions that change no measurement.
  std::vector<Combination> unidentifiable;
  ObservabilityIndices indices;  ///< over the base parameters' columns
  int poses = 0;
};

/// Analyses the Jacobian A (residuals x parameters) of whitened residuals with
/// respect to the free parameters `names`, over `poses` poses. Columns of
/// `nuisance` (other unknowns estimated alongside, e.g. a camera pose) are
/// projected out first. A singular value counts when above `tolerance` * sigma_1.
IdentifiabilityReport analyse_identifiability(const Eigen::MatrixXd& A,
                                              const std::vector<std::string>& names, int poses,
                                              const Eigen::MatrixXd* nuisance = nullptr,
                                              double tolerance = 1e-8);

/// Combinations that `reference` identifies and `actual` does not (empty when
/// `actual` identifies everything `reference` does). Both over the same names.
std::vector<Combination> lost_combinations(const IdentifiabilityReport& reference,
                                           const IdentifiabilityReport& actual);

/// Orthonormal basis (columns) of the identifiable subspace of a report.
Eigen::MatrixXd identifiable_basis(const IdentifiabilityReport& report);

}  // namespace pmcal
