// Kinematics of every built-in mechanism against independent truths: round trips,
// central finite differences, known leg lengths, and a second DKM method.
#include <random>

#include <ceres/rotation.h>

#include "builtin_kernels.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal_catch.hpp"

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pmcal::MechanismModel;

namespace {

constexpr int kPoses = 100;

std::vector<VectorXd> random_poses(const MechanismModel& model, std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  return pmcal::sample_workspace(model, model.nominal(), count, rng);
}

/// Central differences of f: R^k -> R^r at x, one column per coordinate.
template <class F>
MatrixXd central_difference(const F& f, const VectorXd& x, double h) {
  const VectorXd f0 = f(x);
  MatrixXd D(f0.size(), x.size());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    VectorXd plus = x, minus = x;
    plus[j] += h;
    minus[j] -= h;
    D.col(j) = (f(plus) - f(minus)) / (2 * h);
  }
  return D;
}

VectorXd row_major(const MatrixXd& J) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> R = J;
  return Eigen::Map<const VectorXd>(R.data(), R.size());
}

VectorXd rod_ends(const std::vector<pmcal::Rod>& rods) {
  VectorXd v(6 * rods.size());
  for (std::size_t k = 0; k < rods.size(); ++k) v.segment<6>(6 * k) << rods[k].A, rods[k].B;
  return v;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("DKM and IKM invert each other on random workspace poses",
                        "[kinematics]", pmcal::testing::BuiltinModels) {
  const TestType model;
  const VectorXd xi = model.nominal().values();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> mm(0.0, 1e-3);
  const auto poses = random_poses(model, 1, kPoses);
  for (const VectorXd& X : poses) {
    const VectorXd q = model.ikm(xi, X);
    CHECK((model.dkm(xi, q) - X).template lpNorm<Eigen::Infinity>() < 1e-10);
    // A joint vector that no IKM produced: perturb q by about 1 mm.
    VectorXd q2 = q;
    for (Eigen::Index i = 0; i < q2.size(); ++i) q2[i] += mm(rng);
    CHECK((model.ikm(xi, model.dkm(xi, q2, &X)) - q2).template lpNorm<Eigen::Infinity>() < 1e-10);
  }
}

TEMPLATE_LIST_TEST_CASE("The analytic Jacobian equals central differences of the IKM",
                        "[kinematics]", pmcal::testing::BuiltinModels) {
  const TestType model;
  const VectorXd xi = model.nominal().values();
  for (const VectorXd& X : random_poses(model, 2, kPoses)) {
    const MatrixXd fd = central_difference([&](const VectorXd& x) { return model.ikm(xi, x); }, X, 1e-6);
    CHECK((model.jacobian(xi, X) - fd).cwiseAbs().maxCoeff() < 1e-7);
  }
}

TEMPLATE_LIST_TEST_CASE("Parameter derivatives equal central differences",
                        "[kinematics][derivatives]", pmcal::testing::BuiltinModels) {
  const TestType model;
  const VectorXd xi = model.nominal().values();
  const double h = 1e-6, tol = 2e-6;
  for (const VectorXd& X : random_poses(model, 3, 20)) {
    MatrixXd dq_dxi, dJ_dxi, dJ_dX, dX_dxi;
    model.ikm(xi, X, &dq_dxi);
    CHECK((dq_dxi - central_difference([&](const VectorXd& p) { return model.ikm(p, X); }, xi, h))
              .cwiseAbs().maxCoeff() < tol);

    model.jacobian(xi, X, &dJ_dxi, &dJ_dX);
    CHECK((dJ_dxi - central_difference([&](const VectorXd& p) { return row_major(model.jacobian(p, X)); }, xi, h))
              .cwiseAbs().maxCoeff() < tol);
    CHECK((dJ_dX - central_difference([&](const VectorXd& x) { return row_major(model.jacobian(xi, x)); }, X, h))
              .cwiseAbs().maxCoeff() < tol);

    const VectorXd q = model.ikm(xi, X);
    model.dkm(xi, q, &X, &dX_dxi);
    CHECK((dX_dxi - central_difference([&](const VectorXd& p) { return model.dkm(p, q, &X); }, xi, h))
              .cwiseAbs().maxCoeff() < tol);

    std::vector<pmcal::RodJacobians> dRods;
    model.legs(xi, X, &dRods);
    const MatrixXd fd_xi = central_difference([&](const VectorXd& p) { return rod_ends(model.legs(p, X)); }, xi, h);
    const MatrixXd fd_X = central_difference([&](const VectorXd& x) { return rod_ends(model.legs(xi, x)); }, X, h);
    for (std::size_t k = 0; k < dRods.size(); ++k) {
      CHECK((dRods[k].dAB_dxi - fd_xi.middleRows(6 * k, 6)).cwiseAbs().maxCoeff() < tol);
      CHECK((dRods[k].dAB_dX - fd_X.middleRows(6 * k, 6)).cwiseAbs().maxCoeff() < tol);
    }
  }
}

TEST_CASE("I4 rods have length L, a parallelogram's rods are parallel", "[kinematics][i4]") {
  const pmcal::i4::I4Model model;
  pmcal::ParameterSet geometry = model.nominal();
  geometry.set("L", 0.97);  // not the nominal, so that a hard-coded L would fail
  const VectorXd xi = geometry.values();
  for (const VectorXd& X : random_poses(model, 4, kPoses)) {
    const std::vector<pmcal::Rod> rods = model.legs(xi, X);
    REQUIRE(rods.size() == 8);
    for (const auto& rod : rods) CHECK((rod.B - rod.A).norm() == Approx(0.97).epsilon(1e-12));
    for (int leg = 0; leg < 4; ++leg) {
      const Eigen::Vector3d u0 = (rods[2 * leg].B - rods[2 * leg].A).normalized();
      const Eigen::Vector3d u1 = (rods[2 * leg + 1].B - rods[2 * leg + 1].A).normalized();
      CHECK(u0.cross(u1).norm() < 1e-12);
      CHECK(rods[2 * leg].leg == leg);
    }
    // Legs 1 and 3 lean forward, 2 and 4 backward (docs/mechanisms/i4.md).
    CHECK(rods[0].B.x() - rods[0].A.x() > 0);
    CHECK(rods[2].B.x() - rods[2].A.x() < 0);
    CHECK(rods[4].B.x() - rods[4].A.x() > 0);
    CHECK(rods[6].B.x() - rods[6].A.x() < 0);
  }
}

TEST_CASE("I4 closed-form DKM (eq. 5) agrees with a generic Newton DKM", "[kinematics][i4]") {
  const pmcal::i4::I4Model model;
  const VectorXd xi = model.nominal().values();
  const pmcal::PoseBox box = model.workspace_box();
  const VectorXd centre = (box.lower + box.upper) / 2;
  for (const VectorXd& X : random_poses(model, 5, kPoses)) {
    const VectorXd q = model.ikm(xi, X);
    const VectorXd newton = pmcal::internal::newton_dkm(model, xi, q, centre);
    CHECK((model.dkm(xi, q) - newton).lpNorm<Eigen::Infinity>() < 1e-10);
  }
}

TEST_CASE("I4 Jacobian has the structure of eq. (4)", "[kinematics][i4]") {
  const pmcal::i4::I4Model model;
  const VectorXd xi = model.nominal().values();
  for (const VectorXd& X : random_poses(model, 6, 20)) {
    const MatrixXd J = model.jacobian(xi, X);
    const std::vector<pmcal::Rod> rods = model.legs(xi, X);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d u = (rods[2 * i].B - rods[2 * i].A).normalized();
      CHECK(J(i, 0) == Approx(1.0));
      CHECK(J(i, 1) == Approx(u.y() / u.x()).margin(1e-12));
      CHECK(J(i, 2) == Approx(u.z() / u.x()).margin(1e-12));
      CHECK(J(i, 3) == Approx(i < 2 ? 1.0 : -1.0));
    }
  }
}

TEST_CASE("I4 end-effector angle is T / r_pinion", "[kinematics][i4]") {
  const pmcal::i4::I4Model model;
  const VectorXd xi = model.nominal().values();
  const double r = model.nominal().value("r_pinion");
  VectorXd X(4);
  X << 0.7, 0.05, -0.6, 0.02;
  const Eigen::Isometry3d X_BE = model.end_effector(xi, X);
  const Eigen::AngleAxisd aa(X_BE.linear());
  CHECK(aa.angle() == Approx(0.02 / r));
  CHECK(aa.axis().z() == Approx(1.0));
  CHECK((X_BE.translation() - X.head<3>()).norm() < 1e-15);
}

TEST_CASE("Gough legs have length l0 + q and Jacobian rows are Plucker coordinates",
          "[kinematics][gough]") {
  const pmcal::gough::GoughModel model;
  const VectorXd xi = model.nominal().values();
  for (const VectorXd& X : random_poses(model, 8, kPoses)) {
    const VectorXd q = model.ikm(xi, X);
    const std::vector<pmcal::Rod> rods = model.legs(xi, X);
    for (int i = 0; i < 6; ++i)
      CHECK((rods[i].B - rods[i].A).norm() == Approx(xi[36 + i] + q[i]).epsilon(1e-12));

    // dq/d(twist) by differences on SE(3): p <- p + dp, R <- exp([dw]x) R.
    Eigen::Matrix3d R;
    ceres::AngleAxisToRotationMatrix(X.data() + 3, R.data());
    const auto q_of_twist = [&](const VectorXd& twist) {
      Eigen::Matrix3d dR;
      const Eigen::Vector3d dw = twist.tail<3>();
      ceres::AngleAxisToRotationMatrix(dw.data(), dR.data());
      const Eigen::Matrix3d R2 = dR * R;
      VectorXd X2(6);
      X2.head<3>() = X.head<3>() + twist.head<3>();
      ceres::RotationMatrixToAngleAxis(R2.data(), X2.data() + 3);
      return model.ikm(xi, X2);
    };
    const MatrixXd fd = central_difference(q_of_twist, VectorXd::Zero(6), 1e-6);
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d u = (rods[i].B - rods[i].A).normalized();
      const Eigen::Vector3d Rb = rods[i].B - X.head<3>();
      Eigen::Matrix<double, 1, 6> plucker;
      plucker << u.transpose(), Rb.cross(u).transpose();
      CHECK((fd.row(i) - plucker).cwiseAbs().maxCoeff() < 1e-7);
    }
  }
}

TEST_CASE("H4 rods have length L_i", "[kinematics][h4]") {
  const pmcal::h4::H4Model model;
  pmcal::ParameterSet geometry = model.nominal();
  geometry.set("L3", 0.83);
  const VectorXd xi = geometry.values();
  for (const VectorXd& X : random_poses(model, 9, kPoses))
    for (const auto& rod : model.legs(xi, X))
      CHECK((rod.B - rod.A).norm() == Approx(rod.leg == 2 ? 0.83 : 0.8).epsilon(1e-12));
}

TEST_CASE("Poses outside the workspace and bad values are reported, not returned", "[kinematics]") {
  const pmcal::i4::I4Model i4;
  const VectorXd xi = i4.nominal().values();
  VectorXd X(4);
  X << 0.75, 0.0, -1.2, 0.0;  // deeper than the legs reach
  CHECK_THROWS_AS(i4.ikm(xi, X), pmcal::WorkspaceError);
  CHECK_THROWS_WITH(i4.ikm(xi, X), Catch::Contains("outside the workspace") && Catch::Contains("Z=-1.2"));
  CHECK_THROWS_AS(i4.jacobian(xi, X), pmcal::WorkspaceError);
  X[2] = std::nan("");
  CHECK_THROWS_WITH(i4.ikm(xi, X), Catch::Contains("Z is not a finite number"));
  CHECK_THROWS_AS(i4.ikm(xi, VectorXd::Zero(3)), pmcal::InputError);
  // q2 - q1 too small: the legs of a pair would cross.
  CHECK_THROWS_WITH(i4.dkm(xi, (VectorXd(4) << 0.0, -1.5, 0.0, -1.5).finished()),
                    Catch::Contains("no assembly"));

  // The strokes are the geometry's: the kinematics reach past them, the checks refuse.
  const pmcal::gough::GoughModel gough;
  const pmcal::ParameterSet g = gough.nominal();
  VectorXd Xg(6);
  Xg << 0, 0, 1.2, 0, 0, 0;  // legs at least 1.2 m long: q >= 0.45 m, past the 0.3 m stroke
  CHECK((gough.ikm(g.values(), Xg).array() >= 1.2 - 0.75).all());
  CHECK_THROWS_WITH(pmcal::ikm_within_strokes(gough, g, Xg),
                    Catch::Contains("q1 = ") && Catch::Contains("outside the actuator stroke [0, 0.3]"));
  const VectorXd q_long = VectorXd::Constant(6, 0.5);
  CHECK((gough.ikm(g.values(), gough.dkm(g.values(), q_long)) - q_long).lpNorm<Eigen::Infinity>() < 1e-10);
  CHECK_THROWS_AS(pmcal::check_strokes(gough, g.strokes(), q_long), pmcal::WorkspaceError);
  CHECK_NOTHROW(pmcal::check_strokes(gough, g.strokes(), VectorXd::Constant(6, 0.3)));
}

TEMPLATE_LIST_TEST_CASE("pose_from_end_effector inverts end_effector, with exact derivatives",
                        "[kinematics][derivatives]", pmcal::testing::BuiltinModels) {
  const TestType model;
  const VectorXd xi = model.nominal().values();
  for (const VectorXd& X : random_poses(model, 10, 20)) {
    const Eigen::Isometry3d X_BE = model.end_effector(xi, X);
    MatrixXd dX_dtwist, dX_dxi;
    CHECK((model.pose_from_end_effector(xi, X_BE, &dX_dtwist, &dX_dxi) - X).template lpNorm<Eigen::Infinity>() < 1e-12);
    const auto perturbed = [&](const VectorXd& twist) {
      Eigen::Isometry3d T = X_BE;
      T.translation() += twist.head<3>();
      const Eigen::Vector3d dw = twist.tail<3>();
      T.linear() = Eigen::AngleAxisd(dw.norm(), dw.norm() > 0 ? Eigen::Vector3d(dw.normalized()) : Eigen::Vector3d::UnitZ()).toRotationMatrix() * X_BE.linear();
      return model.pose_from_end_effector(xi, T);
    };
    CHECK((dX_dtwist - central_difference(perturbed, VectorXd::Zero(6), 1e-6)).cwiseAbs().maxCoeff() < 1e-7);
    const auto of_xi = [&](const VectorXd& p) { return model.pose_from_end_effector(p, X_BE); };
    CHECK((dX_dxi - central_difference(of_xi, xi, 1e-6)).cwiseAbs().maxCoeff() < 1e-7);
  }
}

TEST_CASE("I4 Jacobian from measured leg directions equals the model's (eq. 4)", "[kinematics][i4]") {
  const pmcal::i4::I4Model model;
  REQUIRE(model.has_jacobian_from_directions());
  REQUIRE_FALSE(pmcal::gough::GoughModel().has_jacobian_from_directions());
  const VectorXd xi = model.nominal().values();
  for (const VectorXd& X : random_poses(model, 11, 20)) {
    const std::vector<pmcal::Rod> rods = model.legs(xi, X);
    std::vector<Eigen::Vector3d> u(4);
    for (int i = 0; i < 4; ++i) u[i] = (rods[2 * i + 1].B - rods[2 * i + 1].A).normalized();
    MatrixXd dJ_du;
    CHECK((model.jacobian_from_directions(xi, u, &dJ_du) - model.jacobian(xi, X)).cwiseAbs().maxCoeff() < 1e-12);
    VectorXd u_flat(12);
    for (int i = 0; i < 4; ++i) u_flat.segment<3>(3 * i) = u[i];
    const auto J_of_u = [&](const VectorXd& v) {
      std::vector<Eigen::Vector3d> w(4);
      for (int i = 0; i < 4; ++i) w[i] = v.segment<3>(3 * i);
      return row_major(model.jacobian_from_directions(xi, w));
    };
    CHECK((dJ_du - central_difference(J_of_u, u_flat, 1e-7)).cwiseAbs().maxCoeff() < 1e-6);
  }
}

TEMPLATE_LIST_TEST_CASE("end_effector twist derivatives equal central differences",
                        "[kinematics][derivatives]", pmcal::testing::BuiltinModels) {
  const TestType model;
  const VectorXd xi = model.nominal().values();
  // Twist of X_BE(v) relative to X_BE(v0): (p - p0, log(R R0^T)).
  const auto twist = [](const Eigen::Isometry3d& T, const Eigen::Isometry3d& T0) {
    VectorXd t(6);
    const Eigen::AngleAxisd aa(T.linear() * T0.linear().transpose());
    t << T.translation() - T0.translation(), aa.angle() * aa.axis();
    return t;
  };
  for (const VectorXd& X : random_poses(model, 12, 20)) {
    MatrixXd dX, dxi;
    const Eigen::Isometry3d X_BE = model.end_effector(xi, X, &dX, &dxi);
    CHECK((dX - central_difference([&](const VectorXd& x) { return twist(model.end_effector(xi, x), X_BE); }, X, 1e-6))
              .cwiseAbs().maxCoeff() < 1e-7);
    // I4: d(theta)/d(r_pinion) = -T / r^2 is large, so compare relative to the scale.
    CHECK((dxi - central_difference([&](const VectorXd& p) { return twist(model.end_effector(p, X), X_BE); }, xi, 1e-6))
              .cwiseAbs().maxCoeff() < 1e-7 * std::max(1.0, dxi.cwiseAbs().maxCoeff()));
  }
}
