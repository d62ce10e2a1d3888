// A simulated I4 session shared by the identification tests: the paper's camera
// placement, its a priori geometry as nominal and a "true" robot millimetres away.
#pragma once

#include <random>

#include "i4_kernel.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/identification/simulate.hpp"

namespace pmcal::testing {

inline Setup i4_setup() {
  Setup setup;
  // Camera 1.5 m in front of the workspace along x_B, looking back along -x_B.
  Eigen::Matrix3d R_BC;
  R_BC.col(2) = -Eigen::Vector3d::UnitX();  // optical axis
  R_BC.col(1) = -Eigen::Vector3d::UnitZ();  // image rows go down
  R_BC.col(0) = R_BC.col(1).cross(R_BC.col(2));
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.linear() = R_BC;
  X_BC.translation() = Eigen::Vector3d(2.25, 0.0, -0.6);
  setup.X_CB = X_BC.inverse();
  setup.X_ET.translation() = Eigen::Vector3d(0.0, 0.0, -0.05);
  setup.X_ET.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return setup;
}

/// Table I's combinations identified by the proposed method, with H, S, q03 nominal.
inline ParameterSet i4_truth() {
  ParameterSet truth = i4::I4Model().nominal();
  truth.set("L", 0.9949);
  truth.set("D", 0.0703);
  truth.set("q02", 1.3886);
  truth.set("q04", 1.3890);
  return truth;
}

/// The paper's four identifiable combinations of a geometry.
inline Eigen::Vector4d i4_combinations(const ParameterSet& g) {
  return {g.value("L"), g.value("H") - g.value("D"), g.value("S") - g.value("q02") / 2,
          g.value("S") - (g.value("q04") - g.value("q03")) / 2};
}

/// Standard deviations of the paper's four combinations from an identification's
/// reported covariance (the combinations are linear in the base parameters).
inline Eigen::Vector4d i4_combination_sd(const Identification& r) {
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(4, static_cast<Eigen::Index>(r.estimated.size()));
  for (std::size_t i = 0; i < r.estimated.size(); ++i) {
    ParameterSet plus = r.geometry;
    plus.values()[static_cast<Eigen::Index>(r.estimated[i])] += 1.0;
    C.col(static_cast<Eigen::Index>(i)) = i4_combinations(plus) - i4_combinations(r.geometry);
  }
  return (C * r.covariance * C.transpose()).diagonal().cwiseSqrt();
}

/// Samples of the three pose sets of the Jacobian method, noise-free.
inline std::vector<Sample> i4_session(const MechanismModel& model, const ParameterSet& truth,
                                      int identification_poses, std::uint64_t seed,
                                      const NoiseLevels& noise = {}) {
  const Setup setup = i4_setup();
  const Eigen::VectorXd xi = truth.values();
  Eigen::VectorXd centre(4);
  centre << 0.75, 0.0, -0.6, 0.0;
  std::vector<Sample> samples;
  for (const auto& q : rotation_set(model, truth, centre, 3, 20))
    samples.push_back(observe(model, xi, setup, q, "base_rotation", noise));
  for (const auto& q : equal_displacement_set(model, truth, centre, 0.4, 20))
    samples.push_back(observe(model, xi, setup, q, "base_translation", noise));
  std::mt19937_64 rng(seed);
  for (const auto& X : sample_workspace(model, truth, identification_poses, rng))
    samples.push_back(observe(model, xi, setup, model.ikm(xi, X), "identification", noise));
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k].image = std::to_string(k);
  return samples;
}

}  // namespace pmcal::testing
