// Gross outlier rows after a fit: a finite encoder value inside the stroke but wrong,
// or a misread board, that a closed-form step (base axes, camera location) would
// otherwise average in silently.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"
#include "pmcal/identification/dataset.hpp"

namespace pmcal {

/// For every sample with a board pose, all pose sets pooled: the gap between the board
/// origin measured in C (p_CT) and the one the DKM of `xi` predicts (X_CB * end_effector *
/// p_ET), whitened by the board position's covariance (z_k, in sd). A row is named when
/// z_k exceeds the median by more than `k` robust sd (1.4826 times the median absolute
/// deviation) and 4.6 (the 99.99 % point for 3 dof). One warning per row, naming the
/// joints file, row, image and set.
std::vector<std::string> board_outlier_warnings(const MechanismModel& model,
                                                const Eigen::VectorXd& xi, const Setup& setup,
                                                const Dataset& data, double k = 5.0);

}  // namespace pmcal
