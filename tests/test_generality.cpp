// The Gough-Stewart platform and the H4 through the methods written for the I4:
// the generalised Jacobian method (rows of J as leg lines), noise-free recovery
// for each mechanism and method, and identifiability against what follows by hand.
#include <random>

#include <Eigen/QR>

#include "gough_kernel.hpp"
#include "h4_kernel.hpp"
#include "i4_kernel.hpp"
#include "pmcal/identification/calibrate.hpp"
#include "pmcal/identification/jacobian_method.hpp"
#include "pmcal/identification/simulate.hpp"
#include "pmcal/core/so3.hpp"
#include "combinations.hpp"
#include "pmcal_catch.hpp"

using Eigen::MatrixXd;
using Eigen::VectorXd;
using namespace pmcal;
using testing::combinations;

namespace {

const gough::GoughModel kGough;
const h4::H4Model kH4;

/// A camera 2.2 m above the base origin looking down (z_C = -z_B), as in the
/// built-in scenes, and a board 2 cm above the end-effector, turned a little.
Setup camera_above(double height) {
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  X_BC.translation() = Eigen::Vector3d(0.2, 0.1, height);
  Setup s;
  s.X_CB = X_BC.inverse();
  s.X_ET.translation() = Eigen::Vector3d(-0.1, 0.05, 0.02);
  s.X_ET.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return s;
}

/// The nominal geometry with every free parameter moved by a 2 mm (sd) draw.
ParameterSet perturbed(const MechanismModel& model, std::uint64_t seed) {
  ParameterSet g = model.nominal();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 2e-3);
  for (std::size_t i = 0; i < g.info().size(); ++i)
    if (!g.fixed(i)) g.values()[static_cast<Eigen::Index>(i)] += gauss(rng);
  return g;
}

/// Noise-free samples: base-axes sets, `count` identification poses and 10 validation poses.
std::vector<Sample> session(const MechanismModel& model, const ParameterSet& truth, const Setup& setup,
                            int count, std::uint64_t seed) {
  const VectorXd xi = truth.values();
  const PoseBox box = model.workspace_box();
  const VectorXd centre = (box.lower + box.upper) / 2;
  const NoiseLevels sigmas{1e-4, 5e-4, 1e-3, 1e-3};  // the weights; no noise is added
  std::vector<Sample> samples;
  for (const auto& q : rotation_set(model, truth, centre, model.pose_dim() - 1, 10))
    samples.push_back(observe(model, xi, setup, q, "base_rotation", sigmas));
  for (const auto& q : equal_displacement_set(model, truth, centre, 0.1, 10))
    samples.push_back(observe(model, xi, setup, q, "base_translation", sigmas));
  std::mt19937_64 rng(seed);
  for (const auto& X : sample_workspace(model, truth, count, rng))
    samples.push_back(observe(model, xi, setup, model.ikm(xi, X), "identification", sigmas));
  for (const auto& X : sample_workspace(model, truth, 10, rng))
    samples.push_back(observe(model, xi, setup, model.ikm(xi, X), "validation", sigmas));
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k].image = std::to_string(k);
  return samples;
}

/// Rigid motions of the gough's base anchors (frame = 0) or platform anchors (1):
/// d a_i = t + w x a_i for the six unit (t, w), over the 42 geometric parameters.
MatrixXd gough_frame_motions(int frame) {
  const VectorXd xi = kGough.nominal().values();
  MatrixXd D = MatrixXd::Zero(42, 6);
  const int first = frame == 0 ? gough::GoughKernel::kA : gough::GoughKernel::kB;
  for (int k = 0; k < 6; ++k) {
    Eigen::Vector3d t = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
    (k < 3 ? t : w)[k % 3] = 1;
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d p = xi.segment<3>(first + 3 * i);
      D.block<3, 1>(first + 3 * i, k) = t + w.cross(p);
    }
  }
  return D;
}

}  // namespace

TEST_CASE("Only the Gough-Stewart platform has Jacobian rows equal to its leg lines", "[generality]") {
  CHECK(jacobian_rows_are_leg_lines(kGough, kGough.nominal().values()));
  CHECK_FALSE(jacobian_rows_are_leg_lines(kH4, kH4.nominal().values()));
  const i4::I4Model i4;
  CHECK_FALSE(jacobian_rows_are_leg_lines(i4, i4.nominal().values()));
}

TEST_CASE("H4 Jacobian from leg directions: the x, y and z columns of the model's", "[generality]") {
  const VectorXd xi = kH4.nominal().values();
  std::mt19937_64 rng(5);
  for (const VectorXd& X : sample_workspace(kH4, kH4.nominal(), 10, rng)) {
    const std::vector<Rod> rods = kH4.legs(xi, X);
    std::vector<Eigen::Vector3d> u(4);
    for (int i = 0; i < 4; ++i) u[i] = (rods[2 * i].B - rods[2 * i].A).normalized();
    const MatrixXd J_u = kH4.jacobian_from_directions(xi, u);
    CHECK((J_u.leftCols(3) - kH4.jacobian(xi, X).leftCols(3)).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(J_u.col(3).array().isNaN().all());
  }
}

TEST_CASE("Line-Jacobian residual derivatives equal central differences", "[generality][derivatives]") {
  const ParameterSet truth = perturbed(kGough, 1);
  const Setup setup = camera_above(2.3);
  const std::vector<Sample> samples = session(kGough, truth, setup, 3, 2);
  FrameUnknowns unknowns;
  unknowns.reference = setup;
  const VectorXd xi = kGough.nominal().values();
  VectorXd nu = VectorXd::Zero(12);
  nu.head<6>() << 1e-3, -2e-3, 5e-4, 1e-3, 2e-3, -1e-3;
  for (const ResidualBlock& block : line_jacobian_blocks(kGough, xi, unknowns, select(samples, "identification"))) {
    MatrixXd J_xi, J_nu;
    const VectorXd r = block(xi, nu, &J_xi, &J_nu);
    REQUIRE(r.size() == 4);
    MatrixXd D_xi(r.size(), xi.size()), D_nu(r.size(), nu.size());
    for (Eigen::Index j = 0; j < xi.size(); ++j) {
      VectorXd a = xi, b = xi;
      a[j] += 1e-7;
      b[j] -= 1e-7;
      D_xi.col(j) = (block(a, nu, nullptr, nullptr) - block(b, nu, nullptr, nullptr)) / 2e-7;
    }
    for (Eigen::Index j = 0; j < nu.size(); ++j) {
      VectorXd a = nu, b = nu;
      a[j] += 1e-7;
      b[j] -= 1e-7;
      D_nu.col(j) = (block(xi, a, nullptr, nullptr) - block(xi, b, nullptr, nullptr)) / 2e-7;
    }
    const double scale = std::max({1.0, J_xi.cwiseAbs().maxCoeff(), J_nu.cwiseAbs().maxCoeff()});
    CHECK((J_xi - D_xi).cwiseAbs().maxCoeff() < 1e-5 * scale);
    CHECK((J_nu - D_nu).cwiseAbs().maxCoeff() < 1e-5 * scale);
  }
}

TEST_CASE("Noise-free data: every method recovers what it identifies, on the Gough-Stewart and the H4",
          "[generality][calibrate]") {
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  struct Case {
    const MechanismModel* model;
    const char* method;
    int rank;  ///< where derived by hand (see the identifiability cases below), else 0
  };
  // Gough: 30 free parameters once the frames are fixed, all identified. H4: 14 free;
  // the ikm misses the one combination below.
  for (const Case& c : {Case{&kGough, "ikm", 30}, Case{&kGough, "legs", 30}, Case{&kGough, "jacobian", 30},
                        Case{&kGough, "joint", 30}, Case{&kH4, "ikm", 13}, Case{&kH4, "legs", 0},
                        Case{&kH4, "jacobian", 0}, Case{&kH4, "joint", 0}}) {
    INFO(c.model->name() << " " << c.method);
    const ParameterSet truth = perturbed(*c.model, 7);
    const std::vector<Sample> samples = session(*c.model, truth, camera_above(2.3), 30, 8);
    const CalibrationReport r = calibrate(*c.model, c.model->nominal(), samples, load_terms(loader, c.method));
    const IdentifiabilityReport& id = r.identification.identifiability;
    if (c.rank > 0) CHECK(id.rank == c.rank);
    CHECK(id.rank > 0);
    CHECK((combinations(id, r.identification.geometry) - combinations(id, truth)).cwiseAbs().maxCoeff() < 1e-7);
    CHECK(r.gaps_identified.stats.rms < 1e-7);
  }
}

TEST_CASE("Identifiability of the Gough-Stewart platform: what the camera cannot see, derived by hand",
          "[generality][identifiability]") {
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  ParameterSet all_free = kGough.nominal();
  for (std::size_t i = 0; i < 42; ++i) all_free.set_fixed(all_free.info()[i].name, false);
  all_free.set_fixed("leg_radius", false);
  const std::vector<Sample> samples = session(kGough, all_free, camera_above(2.3), 30, 4);
  for (const char* method : {"ikm", "legs", "jacobian"}) {
    INFO(method);
    IdentifyOptions options;
    const CalibrationReport r = calibrate(kGough, all_free, samples, load_terms(loader, method));
    const IdentifiabilityReport& id = r.identification.identifiability;
    // No measurement depends on the radius (the lines are the legs' axes); the camera
    // pose absorbs a rigid motion of the base anchors, and the board offset (ikm) or
    // nothing at all (the lines do not see the platform frame) one of the platform anchors.
    CHECK(id.rank == 42 - 12);
    const MatrixXd basis = identifiable_basis(id);  // columns over id.parameters
    REQUIRE(basis.rows() == 43);
    for (int frame : {0, 1}) {
      MatrixXd motions = MatrixXd::Zero(43, 6);
      motions.topRows(42) = gough_frame_motions(frame);
      CHECK((basis.transpose() * motions).cwiseAbs().maxCoeff() < 1e-6);
    }
    VectorXd radius = VectorXd::Zero(43);
    radius[gough::GoughKernel::kRadius] = 1;
    CHECK((basis.transpose() * radius).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEST_CASE("Identifiability of the H4: the side parts' spacing against two actuator positions, by hand",
          "[generality][identifiability]") {
  // s += e with the end-effector moved by e along y_B leaves B_1, B_3 in place and moves
  // B_2, B_4 by 2 e; a2_y, a4_y += 2 e then move legs 2 and 4 rigidly: no joint value
  // and no leg direction changes, and the board offset absorbs the end-effector's move.
  // Only the legs' positions (line moments) show it.
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  const ParameterSet nominal = kH4.nominal();
  const std::vector<Sample> samples = session(kH4, perturbed(kH4, 3), camera_above(2.3), 30, 5);
  for (const char* method : {"ikm", "jacobian", "legs"}) {
    INFO(method);
    const CalibrationReport r = calibrate(kH4, nominal, samples, load_terms(loader, method));
    const IdentifiabilityReport& id = r.identification.identifiability;
    Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(id.parameters.size()));
    for (std::size_t j = 0; j < id.parameters.size(); ++j) {
      const std::string& name = id.parameters[j];
      v[static_cast<Eigen::Index>(j)] = name == "s" ? 1.0 : (name == "a2_y" || name == "a4_y") ? 2.0 : 0.0;
    }
    const double seen = (identifiable_basis(id).transpose() * v).norm() / v.norm();
    if (std::string(method) == "legs")
      CHECK(seen > 0.1);
    else
      CHECK(seen < 1e-6);
  }
}

TEST_CASE("Joint (ikm + legs) on noisy H4 data: the residuals are as large as the noise says",
          "[generality][calibrate]") {
  // Board angle noise dominates the board's position noise, as with the board observer;
  // the board's lever arm to E is then what the IKM weights must get right, and it is
  // only known once the legs have fixed the board offset along z_B.
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  const ParameterSet truth = perturbed(kH4, 11);
  Setup setup = camera_above(2.3);
  setup.X_ET.translation() = Eigen::Vector3d(-0.14, 0.09, 0.1);
  const NoiseLevels noise{2e-5, 2e-3, 5e-4, 3.5e-4};
  std::vector<Sample> samples = session(kH4, truth, setup, 30, 12);
  std::mt19937_64 rng(13);
  for (Sample& s : samples) {
    s = observe(kH4, truth.values(), setup, s.q, s.set, noise);
    add_noise(s, noise, rng);
  }
  for (const char* method : {"ikm", "legs", "joint"}) {
    INFO(method);
    const Identification id = identify_terms(kH4, kH4.nominal(), samples, load_terms(loader, method));
    // 2 cost / dof is chi-square / dof: 1 within a few tenths over some 300 residuals.
    CHECK(id.variance_factor > 0.7);
    CHECK(id.variance_factor < 1.4);
    REQUIRE(!id.combinations.empty());
    for (const IdentifiedCombination& c : id.combinations) {
      INFO(c.combination.text());
      CHECK(std::abs(c.value - testing::value_of(c.combination, truth)) < 4.5 * c.sd);
    }
  }
}

TEST_CASE("The H4 Jacobian method refuses identification images without board poses", "[generality]") {
  // It takes x_B from the camera pose located on them (docs/mechanisms/h4.md).
  const PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  std::vector<Sample> samples = session(kH4, perturbed(kH4, 7), camera_above(2.3), 30, 8);
  for (Sample& s : samples)
    if (s.set == "identification") s.board.reset();
  CHECK_THROWS_WITH(identify_terms(kH4, kH4.nominal(), samples, load_terms(loader, "jacobian")),
                    Catch::Contains("at least 3 board poses in the identification set"));
}

TEST_CASE("H4 Jacobian residuals follow the camera rotation: derivatives equal central differences",
          "[generality][derivatives]") {
  const Setup setup = camera_above(2.3);
  const std::vector<Sample> samples = session(kH4, perturbed(kH4, 2), setup, 4, 3);
  const VectorXd xi = kH4.nominal().values();
  const Eigen::Matrix3d R_CB = setup.X_CB.linear();
  const BaseAxes axes = estimate_base_axes(kH4, xi, select(samples, "base_rotation"),
                                           select(samples, "base_translation"), 3, &R_CB);
  REQUIRE(axes.refine);
  VectorXd nu = VectorXd::Zero(12);
  nu.head<3>() << 2e-3, -1e-3, 3e-3;
  for (const MeasuredJacobian& m : measure_jacobians(kH4, xi, axes, select(samples, "identification"))) {
    MatrixXd dr_dxi, dr_dnu;
    const VectorXd r = jacobian_residuals(kH4, xi, m, &dr_dxi, &nu, &dr_dnu);
    REQUIRE(r.size() == 8);  // the x and y columns of four legs
    MatrixXd D(r.size(), 12);
    for (int j = 0; j < 12; ++j) {
      VectorXd a = nu, b = nu;
      a[j] += 1e-7;
      b[j] -= 1e-7;
      D.col(j) = (jacobian_residuals(kH4, xi, m, nullptr, &a) - jacobian_residuals(kH4, xi, m, nullptr, &b)) / 2e-7;
    }
    CHECK((dr_dnu - D).cwiseAbs().maxCoeff() < 1e-5 * std::max(1.0, dr_dnu.cwiseAbs().maxCoeff()));
    CHECK(dr_dnu.rightCols(9).cwiseAbs().maxCoeff() == 0.0);  // only the camera rotation
  }
}

namespace {

/// A random covariance with standard deviations `sd` along `basis` (6 x k) and
/// correlations up to ~0.8 between them, and a factor F with F F^T = covariance.
struct Covariance {
  MatrixXd C, F;
};

Covariance random_covariance(const MatrixXd& basis, const VectorXd& sd, std::mt19937_64& rng) {
  std::normal_distribution<double> gauss;
  const Eigen::Index k = sd.size();
  MatrixXd A(k, k);
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = 0; j < k; ++j) A(i, j) = (i == j ? 1.0 : 0.0) + 0.5 * gauss(rng);
  MatrixXd R = A * A.transpose();  // then scaled to a correlation matrix
  const VectorXd d = R.diagonal().cwiseSqrt().cwiseInverse();
  R = d.asDiagonal() * R * d.asDiagonal();
  const MatrixXd Cz = sd.asDiagonal() * R * sd.asDiagonal();
  const MatrixXd L = Cz.llt().matrixL();
  return {basis * Cz * basis.transpose(), basis * L};
}

/// Mean of r r^T over the blocks' residuals at (xi, nu = 0), one evaluation per trial.
MatrixXd residual_second_moment(const std::vector<std::vector<VectorXd>>& residuals) {
  const Eigen::Index n = residuals.front().front().size();
  MatrixXd M = MatrixXd::Zero(n, n);
  int count = 0;
  for (const auto& trial : residuals)
    for (const VectorXd& r : trial) {
      REQUIRE(r.size() == n);
      M += r * r.transpose();
      ++count;
    }
  return M / count;
}

}  // namespace

TEST_CASE("Full observation covariances whiten the IKM, legs and line-Jacobian residuals",
          "[generality][covariance]") {
  // Each board pose and rod line gets its own correlated, anisotropic covariance (the
  // rods' in (u, m), rank 4), the observations are drawn from it, and the residuals at
  // the truth must come out with unit covariance. With the standard deviations alone
  // they must not: the test can tell full whitening from per-axis weights.
  const ParameterSet truth = perturbed(kGough, 3);
  const VectorXd xi = truth.values();
  const Setup setup = camera_above(2.2);
  const std::vector<Sample> clean = session(kGough, truth, setup, 4, 5);
  FrameUnknowns unknowns;
  unknowns.reference = setup;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss;
  // One covariance per observation, kept over the trials.
  std::vector<Sample> design;
  for (const Sample* s : select(clean, "identification")) design.push_back(*s);
  std::vector<Covariance> board_cov, rod_cov;
  for (Sample& s : design) {
    REQUIRE(s.board);
    VectorXd sd(6);
    sd << 3e-4, 3e-4, 2e-3, 2e-3, 2e-3, 5e-4;
    board_cov.push_back(random_covariance(MatrixXd::Identity(6, 6), sd, rng));
    s.board->covariance = board_cov.back().C;
    s.board->sigma = board_cov.back().C.diagonal().cwiseSqrt();
    for (RodObservation& r : s.rods) {
      REQUIRE(r.m_C);
      // Across the line: du = a1 e1 + a2 e2, dp = b1 e1 + b2 e2 (p the point nearest C),
      // dm = dp x u + p x du.
      const Eigen::Vector3d u = r.u_C, p = u.cross(*r.m_C);
      const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
      MatrixXd basis = MatrixXd::Zero(6, 4);
      basis.block<3, 1>(0, 0) = e1;
      basis.block<3, 1>(0, 1) = e2;
      basis.block<3, 1>(3, 0) = p.cross(e1);
      basis.block<3, 1>(3, 1) = p.cross(e2);
      basis.block<3, 1>(3, 2) = e1.cross(u);
      basis.block<3, 1>(3, 3) = e2.cross(u);
      rod_cov.push_back(random_covariance(basis, Eigen::Vector4d(2e-4, 3e-3, 2e-4, 4e-3), rng));
      r.covariance = rod_cov.back().C;
      r.sigma_u = 3e-3;
      r.sigma_m = 4e-3;
    }
  }
  constexpr int kTrials = 300;
  std::vector<std::vector<VectorXd>> ikm(kTrials), legs(kTrials), lines(kTrials), legs_sd(kTrials);
  for (int t = 0; t < kTrials; ++t) {
    std::vector<Sample> noisy = design;
    std::size_t b = 0, k = 0;
    for (Sample& s : noisy) {
      VectorXd z(6);
      for (auto& v : z) v = gauss(rng);
      const VectorXd n = board_cov[b++].F * z;  // (dp, dw)
      s.board->X_CT.translation() += n.head<3>();
      s.board->X_CT.linear() = exp_so3(n.tail<3>()) * s.board->X_CT.linear();
      for (RodObservation& r : s.rods) {
        VectorXd y(4);
        for (auto& v : y) v = gauss(rng);
        const VectorXd n_um = rod_cov[k++].F * y;
        const Eigen::Vector3d u = (r.u_C + n_um.head<3>()).normalized();
        Eigen::Vector3d m = *r.m_C + n_um.tail<3>();
        r.u_C = u;
        r.m_C = m - m.dot(u) * u;
      }
    }
    std::vector<const Sample*> ptrs;
    for (const Sample& s : noisy) ptrs.push_back(&s);
    const VectorXd nu = VectorXd::Zero(12);
    for (const auto& block : ikm_blocks(kGough, xi, unknowns, ptrs)) ikm[t].push_back(block(xi, nu, nullptr, nullptr));
    for (const auto& block : leg_blocks(kGough, unknowns, ptrs)) legs[t].push_back(block(xi, nu, nullptr, nullptr));
    for (const auto& block : line_jacobian_blocks(kGough, xi, unknowns, ptrs))
      lines[t].push_back(block(xi, nu, nullptr, nullptr));
    for (Sample& s : noisy)
      for (RodObservation& r : s.rods) r.covariance.reset();
    for (const auto& block : leg_blocks(kGough, unknowns, ptrs)) legs_sd[t].push_back(block(xi, nu, nullptr, nullptr));
  }
  // 300 trials x 4 images (x 6 rods): the diagonal's sampling error is ~6% (3% for rods).
  for (const auto& [name, residuals] :
       {std::pair{"ikm", &ikm}, std::pair{"legs", &legs}, std::pair{"line jacobian", &lines}}) {
    const MatrixXd M = residual_second_moment(*residuals);
    INFO(name << ": mean r r^T =\n" << M);
    CHECK(M.rows() >= 4);
    CHECK((M - MatrixXd::Identity(M.rows(), M.cols())).cwiseAbs().maxCoeff() < 0.15);
  }
  const MatrixXd M_sd = residual_second_moment(legs_sd);
  INFO("legs with the standard deviations only: mean r r^T =\n" << M_sd);
  CHECK((M_sd - MatrixXd::Identity(4, 4)).cwiseAbs().maxCoeff() > 0.5);

  // A covariance that leaves a component across the line unweighted is named, not used.
  std::vector<Sample> bad = design;
  bad[1].rods[2].covariance = Matrix6d::Zero();
  std::vector<const Sample*> bad_ptrs;
  for (const Sample& s : bad) bad_ptrs.push_back(&s);
  CHECK_THROWS_WITH(leg_blocks(kGough, unknowns, bad_ptrs),
                    Catch::Contains(fmt::format("image '{}', rod {}", bad[1].image, bad[1].rods[2].rod)) &&
                        Catch::Contains("not positive definite across the line"));
}
