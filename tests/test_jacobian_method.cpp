// The Jacobian method (eq. 8) and the identifiability analysis on simulated I4 data.
#include <random>

#include "i4_scenario.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/identification/jacobian_method.hpp"
#include "pmcal_catch.hpp"

using Eigen::MatrixXd;
using Eigen::VectorXd;
using namespace pmcal;

namespace {

const i4::I4Model kModel;

std::vector<ResidualBlock> blocks_of(const std::vector<MeasuredJacobian>& measured) {
  return jacobian_blocks(kModel, measured);
}

/// Projector onto the span of the paper's four combinations, over the 7 free parameters.
MatrixXd paper_projector(const std::vector<std::string>& names) {
  MatrixXd C = MatrixXd::Zero(static_cast<Eigen::Index>(names.size()), 4);
  const auto at = [&](const std::string& n) {
    return std::find(names.begin(), names.end(), n) - names.begin();
  };
  C(at("L"), 0) = 1;
  C(at("H"), 1) = 1, C(at("D"), 1) = -1;
  C(at("S"), 2) = 1, C(at("q02"), 2) = -0.5;
  C(at("S"), 3) = 1, C(at("q04"), 3) = -0.5, C(at("q03"), 3) = 0.5;
  const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(C).householderQ() * MatrixXd::Identity(C.rows(), 4);
  return Q * Q.transpose();
}

struct Prepared {
  std::vector<Sample> samples;
  BaseAxes axes;
  std::vector<MeasuredJacobian> measured;
};

/// `seed` draws the identification poses, `noise_seed` the noise.
Prepared prepare(const ParameterSet& truth, int poses, std::uint64_t seed, const NoiseLevels& noise = {},
                 bool noisy_boards = true, std::uint64_t noise_seed = 0) {
  Prepared p;
  p.samples = testing::i4_session(kModel, truth, poses, seed, noise);
  std::mt19937_64 rng(noise_seed ? noise_seed : seed + 1);
  NoiseLevels applied = noise;
  if (!noisy_boards) applied.board_angle = applied.board_position = 0;
  for (Sample& s : p.samples) add_noise(s, applied, rng);
  const VectorXd nominal = kModel.nominal().values();
  p.axes = estimate_base_axes(kModel, nominal, select(p.samples, sets::kBaseRotation),
                              select(p.samples, sets::kBaseTranslation), 3);
  p.measured = measure_jacobians(kModel, nominal, p.axes, select(p.samples, sets::kIdentification));
  return p;
}

}  // namespace

TEST_CASE("Identifiability of the I4 Jacobian method: the paper's four combinations", "[identification]") {
  const Prepared p = prepare(kModel.nominal(), 20, 1);
  const ParameterSet nominal = kModel.nominal();
  const IdentifiabilityReport report =
      analyse_identifiability(stacked_jacobian(blocks_of(p.measured), nominal),
                              [&] {
                                std::vector<std::string> n;
                                for (auto i : nominal.free_indices()) n.push_back(nominal.info()[i].name);
                                return n;
                              }(),
                              20);
  CHECK(report.parameters.size() == 7);
  CHECK(report.rank == 4);
  CHECK(report.unidentifiable.size() == 3);
  const MatrixXd B = identifiable_basis(report);
  CHECK((B * B.transpose() - paper_projector(report.parameters)).cwiseAbs().maxCoeff() < 1e-9);
  // Every unidentifiable direction leaves the four combinations unchanged.
  const MatrixXd P = paper_projector(report.parameters);
  for (const Combination& c : report.unidentifiable)
    CHECK((P * c.vector(report.parameters)).norm() < 1e-9);
  CHECK(report.indices.O1 > 0);
  CHECK(report.indices.O2 == Approx(report.indices.O3 / report.singular_values[0]).epsilon(0.5));
}

TEST_CASE("Base axes from noise-free board poses are exact", "[identification]") {
  const Prepared p = prepare(testing::i4_truth(), 5, 2);
  const Eigen::Matrix3d R_CB = testing::i4_setup().X_CB.linear();
  CHECK((p.axes.R_CB - R_CB).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(p.axes.axes_angle_error < 1e-9);
}

TEST_CASE("Jacobian residual derivatives equal central differences", "[identification][derivatives]") {
  const Prepared p = prepare(testing::i4_truth(), 5, 3, {0, 0, 1e-3, 0});
  const VectorXd xi = kModel.nominal().values();
  for (const MeasuredJacobian& m : p.measured) {
    MatrixXd J;
    jacobian_residuals(kModel, xi, m, &J);
    MatrixXd fd(J.rows(), J.cols());
    for (Eigen::Index j = 0; j < xi.size(); ++j) {
      VectorXd a = xi, b = xi;
      a[j] += 1e-7;
      b[j] -= 1e-7;
      fd.col(j) = (jacobian_residuals(kModel, a, m) - jacobian_residuals(kModel, b, m)) / 2e-7;
    }
    CHECK((J - fd).cwiseAbs().maxCoeff() < 1e-4 * std::max(1.0, J.cwiseAbs().maxCoeff()));
  }
}

TEST_CASE("Noise-free data: the Jacobian method recovers the true combinations", "[identification]") {
  const ParameterSet truth = testing::i4_truth();
  const Prepared p = prepare(truth, 20, 4);
  const Identification result = identify(kModel.nominal(), blocks_of(p.measured), 20);
  CHECK(result.estimated.size() == 4);
  CHECK((testing::i4_combinations(result.geometry) - testing::i4_combinations(truth)).cwiseAbs().maxCoeff() < 1e-8);
  // The a priori set is millimetres away: the test would fail if nothing moved.
  CHECK((testing::i4_combinations(kModel.nominal()) - testing::i4_combinations(truth)).cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("Degenerate pose sets are reported with the lost combination", "[identification]") {
  const ParameterSet nominal = kModel.nominal();
  const Prepared rich = prepare(nominal, 20, 5);
  std::vector<std::string> names;
  for (auto i : nominal.free_indices()) names.push_back(nominal.info()[i].name);
  const IdentifiabilityReport reference =
      analyse_identifiability(stacked_jacobian(blocks_of(rich.measured), nominal), names, 20);
  // All poses equal: one image's worth of information, repeated.
  std::vector<MeasuredJacobian> same(10, rich.measured.front());
  const IdentifiabilityReport degenerate =
      analyse_identifiability(stacked_jacobian(blocks_of(same), nominal), names, 10);
  CHECK(degenerate.rank < reference.rank);
  const std::vector<Combination> lost = lost_combinations(reference, degenerate);
  CHECK(static_cast<int>(lost.size()) == reference.rank - degenerate.rank);
  for (const Combination& c : lost) CHECK_FALSE(c.text().empty());

  // No rotation in the base-rotation set: z_B is undetermined, and that is an error.
  std::vector<Sample> frozen = rich.samples;
  for (Sample& s : frozen)
    if (s.set == sets::kBaseRotation) s = frozen.front();
  CHECK_THROWS_WITH(estimate_base_axes(kModel, nominal.values(), select(frozen, sets::kBaseRotation),
                                       select(frozen, sets::kBaseTranslation), 3),
                    Catch::Contains("does not rotate the board"));
}

TEST_CASE("Monte Carlo: the spread of the estimates matches the reported bound", "[identification][montecarlo]") {
  const ParameterSet truth = testing::i4_truth();
  const NoiseLevels noise{0, 0, 2e-3, 1e-3};
  constexpr int kTrials = 200;
  std::vector<Eigen::Vector4d> estimates;
  Eigen::Vector4d bound_sd = Eigen::Vector4d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    // One design (pose set), as the bound is for a given design; fresh noise each trial.
    const Prepared p = prepare(truth, 20, 42, noise, false, 1000 + t);
    const Identification r = identify(kModel.nominal(), blocks_of(p.measured), 20);
    estimates.push_back(testing::i4_combinations(r.geometry));
    bound_sd += testing::i4_combination_sd(r) / kTrials;
  }
  Eigen::Vector4d mean = Eigen::Vector4d::Zero(), var = Eigen::Vector4d::Zero();
  for (const auto& e : estimates) mean += e / kTrials;
  for (const auto& e : estimates) var += (e - mean).cwiseAbs2() / (kTrials - 1);
  const Eigen::Vector4d spread = var.cwiseSqrt();
  const Eigen::Vector4d truth_c = testing::i4_combinations(truth);
  for (int i = 0; i < 4; ++i) {
    INFO("combination " << i << ": spread " << spread[i] << ", bound " << bound_sd[i]);
    CHECK(spread[i] / bound_sd[i] == Approx(1.0).margin(0.2));
    CHECK(std::abs(mean[i] - truth_c[i]) < 3 * spread[i] / std::sqrt(kTrials));
  }
}

TEST_CASE("Poses at one height keep the four combinations; poses along x_B lose one", "[identification]") {
  // J depends on the pose through the legs' directions, i.e. on Y and Z only
  // (eq. 4): one height with Y varying still identifies all four; a line along
  // x_B gives one Jacobian over and over, like a single pose.
  const ParameterSet nominal = kModel.nominal();
  std::vector<std::string> names;
  for (auto i : nominal.free_indices()) names.push_back(nominal.info()[i].name);
  const auto report_for = [&](const std::vector<VectorXd>& poses) {
    std::vector<Sample> samples;
    for (const VectorXd& X : poses)
      samples.push_back(observe(kModel, nominal.values(), testing::i4_setup(), kModel.ikm(nominal.values(), X),
                                "identification", {0, 0, 1e-3, 1e-3}));
    std::vector<const Sample*> ptrs;
    for (const Sample& s : samples) ptrs.push_back(&s);
    const BaseAxes axes{testing::i4_setup().X_CB.linear(), 0};
    return analyse_identifiability(
        stacked_jacobian(blocks_of(measure_jacobians(kModel, nominal.values(), axes, ptrs)), nominal),
        names, static_cast<int>(poses.size()));
  };
  std::vector<VectorXd> flat, along_x;
  for (double x : {0.55, 0.7, 0.85, 1.0})
    for (double y : {-0.15, 0.0, 0.15}) {
      flat.push_back((VectorXd(4) << x, y, -0.6, 0.02).finished());
      along_x.push_back((VectorXd(4) << x + y / 10, 0.05, -0.6, 0.02).finished());
    }
  CHECK(report_for(flat).rank == 4);
  const IdentifiabilityReport line = report_for(along_x);
  CHECK(line.rank == 3);
  CHECK(lost_combinations(report_for(flat), line).size() == 1);
}

TEST_CASE("Physical bounds: a start value outside them is refused", "[identification]") {
  // L enters the kinematics squared, so a negative L would fit the data as well.
  ParameterSet start = kModel.nominal();
  start.set("L", -start.value("L"));
  const Prepared p = prepare(testing::i4_truth(), 20, 6);
  CHECK_THROWS_WITH(identify(start, blocks_of(p.measured), 20),
                    Catch::Contains("parameter 'L' is outside its bounds (0, inf)"));
}
