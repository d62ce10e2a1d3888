// One calibration run on recorded samples: a method (or a mixture), the
// identification, and its validation. What `pmcal calibrate` does to a dataset.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "pmcal/identification/error_term.hpp"
#include "pmcal/identification/frame_terms.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/identification/jacobian_method.hpp"
#include "pmcal/identification/validation.hpp"

namespace pmcal {

/// Table II and III of a calibrated geometry, and its held-out prediction.
struct CalibrationValidation {
  /// Displacement gaps with the nominal and the identified geometry, on the
  /// validation set (the identification set if there is none).
  std::string validation_set;
  DisplacementGaps gaps_nominal, gaps_identified;
  std::optional<Straightness> line_nominal, line_identified;  ///< Table III, if a line set exists
  /// Held-out prediction: board positions measured through the estimated camera
  /// pose against the DKM's, on the validation set.
  std::optional<PredictionErrors> prediction_nominal, prediction_identified;
};

struct CalibrationReport : CalibrationValidation {
  std::string method;  ///< the terms' names, joined by '+'
  Identification identification;
  Setup setup;                   ///< camera pose and board offset at the solution
  int poses = 0;                 ///< identification poses used
};

/// The camera pose and board offset that best explain the board poses of `samples`
/// with geometry `xi` fixed: Levenberg-Marquardt on X_CT = X_CB X_BE(DKM(q)) X_ET, each
/// pose whitened by its standard deviations, from initial_setup(). Every geometry is
/// validated with its own best placement, so that the gaps compare geometries only.
Setup fit_setup(const MechanismModel& model, const Eigen::VectorXd& xi,
                const std::vector<const Sample*>& samples);

/// Validates geometry `xi` against the nominal `xi0` on `samples` (section IV.D). The
/// identified geometry is seen through `setup`; the nominal ("before calibration")
/// through its own fit_setup() on the identification set's board poses when it has 3
/// or more, so that it does not depend on the method. Empty when the validation set
/// has fewer than 2 board poses.
CalibrationValidation validate_calibration(const MechanismModel& model, const Eigen::VectorXd& xi0,
                                           const Eigen::VectorXd& xi, const Setup& setup,
                                           const std::vector<Sample>& samples);

/// The identification of calibrate() without its checks: every term's blocks over the
/// identification set, weighed at `nominal` and the camera pose located with it, then,
/// for terms that read board poses, weighed again at that solution and solved once
/// more. `setup`, if given, receives the camera pose and board offset at the solution.
Identification identify_terms(const MechanismModel& model, const ParameterSet& nominal,
                              const std::vector<Sample>& samples,
                              const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                              const IdentifyOptions& options = {}, Setup* setup = nullptr);

/// Calibrates `nominal`'s free parameters from `samples` with the error terms
/// `terms` in one problem (see load_terms()). Before any long work, throws
/// InputError when the samples lack what the terms need, and when the pose set
/// identifies fewer combinations than 100 workspace poses would, naming the
/// combinations it loses.
CalibrationReport calibrate(const MechanismModel& model, const ParameterSet& nominal,
                            const std::vector<Sample>& samples,
                            const std::vector<std::shared_ptr<const ErrorTerm>>& terms,
                            const IdentifyOptions& options = {});

}  // namespace pmcal
