// KernelModel<K>: turns a mechanism kernel, whose kinematics are written once as
// templates on the scalar type, into a MechanismModel with exact derivatives
// (ceres::Jet forward-mode automatic differentiation; no finite differences).
//
// A kernel is a struct of static members:
//
//   struct MyKernel {
//     static constexpr int kActuators = n, kPoseDim = m, kParams = p, kRods = r;
//     static std::string Name();
//     static std::vector<std::string> PoseNames();          // m names
//     static std::vector<ParameterInfo> Parameters();       // p parameters
//     static PoseBox Workspace();                           // box of commanded poses
//     // q = IKM(xi, X); returns 0, or the 1-based index of a leg that cannot reach X.
//     template <typename T> static int Ikm(const T* xi, const T* X, T* q);
//     // J = dq/dX, n x m row-major, written analytically (so that dJ/dxi is exact).
//     template <typename T> static void Jacobian(const T* xi, const T* X, T* J);
//     // For each rod: A (3) then B (3), in the base frame.
//     template <typename T> static void RodEnds(const T* xi, const T* X, T* ends);
//     // End-effector position p_BE (3) and rotation R_BE (3 x 3, column-major).
//     template <typename T> static void EndEffector(const T* xi, const T* X, T* p, T* R);
//     static int RodLeg(int rod);
//     static double RodRadius(const double* xi, int rod);
//     // Optional: default stroke of each actuator (default: unlimited); a geometry
//     // carries its own (ParameterSet::strokes()), starting from these.
//     static PoseBox JointLimits();
//     // Optional: DKM (closed form, or a Newton of its own); nullptr on success,
//     // otherwise why q has no assembly. Without it, a generic Newton is used.
//     static const char* Dkm(const double* xi, const double* q, const double* seed, double* X);
//     // Optional: X from an end-effector frame (p, R column-major); default:
//     // the pose is the position and the rotation vector of R.
//     template <typename T> static void PoseFromEndEffector(const T* xi, const T* p, const T* R, T* X);
//     // Optional: period of each pose coordinate, 0 if none (default: none).
//     template <typename T> static void PosePeriods(const T* xi, T* period);
//     // Optional: J from one unit leg direction per leg (3 n values, in R_B);
//     // NaN for the entries that the directions alone do not determine.
//     template <typename T> static void JacobianFromDirections(const T* xi, const T* u, T* J);
//     // Optional: what the Jacobian method measures J from (mechanism.hpp; default:
//     // kFromDirections with JacobianFromDirections, otherwise kNone), and where x_B
//     // comes from (default: kEqualDisplacements).
//     static constexpr LegJacobian kLegJacobian = LegJacobian::kRowsAreLegLines;
//     static constexpr BaseAxisX kBaseAxisX = BaseAxisX::kCameraPose;
//     // Optional, both or neither: how the geometry maps onto a URDF (urdf_geometry.hpp,
//     // docs/urdf.md). Urdf describes xi drawn at pose X; FromUrdf sets every
//     // parameter, each read from one place of the description. Without them,
//     // `pmcal urdf` says that the mechanism does not describe its URDF.
//     static UrdfGeometry Urdf(const double* xi, const double* X);
//     static void FromUrdf(const UrdfGeometry& urdf, double* xi);
//   };
//
// Wrap it as `KernelModel<MyKernel>` and export it with PMCAL_MECHANISM_PLUGIN.
#pragma once

#include <array>
#include <cmath>
#include <concepts>
#include <limits>
#include <string>
#include <vector>

#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <Eigen/LU>

#include "pmcal/core/error.hpp"
#include "pmcal/core/mechanism.hpp"

namespace pmcal {

template <class K>
concept MechanismKernel =
    requires {
      { K::kActuators } -> std::convertible_to<int>;
      { K::kPoseDim } -> std::convertible_to<int>;
      { K::kParams } -> std::convertible_to<int>;
      { K::kRods } -> std::convertible_to<int>;
      { K::Name() } -> std::convertible_to<std::string>;
      { K::PoseNames() } -> std::convertible_to<std::vector<std::string>>;
      { K::Parameters() } -> std::convertible_to<std::vector<ParameterInfo>>;
      { K::Workspace() } -> std::convertible_to<PoseBox>;
      { K::RodLeg(0) } -> std::convertible_to<int>;
    } &&
    requires(const double* in, double* out) {
      { K::template Ikm<double>(in, in, out) } -> std::convertible_to<int>;
      K::template Jacobian<double>(in, in, out);
      K::template RodEnds<double>(in, in, out);
      K::template EndEffector<double>(in, in, out, out);
      { K::RodRadius(in, 0) } -> std::convertible_to<double>;
    };

/// The optional URDF part of a kernel (see above).
template <class K>
concept DescribesUrdf = requires(const double* in, double* out, const UrdfGeometry& urdf) {
  { K::Urdf(in, in) } -> std::convertible_to<UrdfGeometry>;
  K::FromUrdf(urdf, out);
};

namespace internal {
/// Generic DKM: Newton on the pose coordinates with step halving; throws when it
/// does not converge. Used when a kernel has no Dkm of its own.
Eigen::VectorXd newton_dkm(const MechanismModel& model, const Eigen::VectorXd& xi,
                           const Eigen::VectorXd& q, const Eigen::VectorXd& X_seed);
/// Checks sizes and finiteness of a geometry, a pose or a joint vector.
void check_vector(const MechanismModel& model, const Eigen::VectorXd& v, int expected,
                  const char* what, const std::vector<std::string>* names);
[[noreturn]] void throw_unreachable(const MechanismModel& model, const Eigen::VectorXd& X,
                                    int leg);
/// Throws Error unless the kernel's default strokes have n entries, none NaN, lower < upper.
void check_default_strokes(const MechanismModel& model);
[[noreturn]] void throw_no_assembly(const MechanismModel& model, const Eigen::VectorXd& q,
                                    const char* why);
[[noreturn]] void throw_no_urdf(const MechanismModel& model);
}  // namespace internal

template <MechanismKernel K>
class KernelModel final : public MechanismModel {
 public:
  static constexpr int n = K::kActuators, m = K::kPoseDim, p = K::kParams, r = K::kRods;
  static_assert(DescribesUrdf<K> || (
                                        !requires { &K::Urdf; } && !requires { &K::FromUrdf; }),
                "a kernel describes its URDF with both Urdf and FromUrdf, or with neither");

  KernelModel()
      : name_(K::Name()), pose_names_(K::PoseNames()), info_(K::Parameters()),
        box_(K::Workspace()) {
    if (static_cast<int>(pose_names_.size()) != m || static_cast<int>(info_.size()) != p)
      throw Error(fmt::format("mechanism kernel '{}' declares {} pose names and {} parameters, "
                              "but kPoseDim = {} and kParams = {}",
                              name_, pose_names_.size(), info_.size(), m, p));
    internal::check_default_strokes(*this);
  }

  const std::string& name() const override { return name_; }
  int num_actuators() const override { return n; }
  int pose_dim() const override { return m; }
  const std::vector<std::string>& pose_names() const override { return pose_names_; }
  const std::vector<ParameterInfo>& parameter_info() const override { return info_; }
  PoseBox workspace_box() const override { return box_; }
  PoseBox joint_limits() const override {
    if constexpr (requires { K::JointLimits(); }) {
      return K::JointLimits();
    } else {
      constexpr double inf = std::numeric_limits<double>::infinity();
      return {Eigen::VectorXd::Constant(n, -inf), Eigen::VectorXd::Constant(n, inf)};
    }
  }

  Eigen::VectorXd ikm(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                      Eigen::MatrixXd* dq_dxi = nullptr,
                      Eigen::MatrixXd* dq_dX = nullptr) const override {
    check_xi_X(xi, X);
    Eigen::VectorXd q(n);
    if (const int leg = K::Ikm(xi.data(), X.data(), q.data()))
      internal::throw_unreachable(*this, X, leg);
    if (dq_dX) {
      using Jet = ceres::Jet<double, p + m>;
      std::array<Jet, p> xi_j = seed_jets<Jet, p>(xi, 0);
      std::array<Jet, m> X_j = seed_jets<Jet, m>(X, p);
      std::array<Jet, n> q_j;
      K::Ikm(xi_j.data(), X_j.data(), q_j.data());
      if (dq_dxi) dq_dxi->resize(n, p);
      dq_dX->resize(n, m);
      for (int i = 0; i < n; ++i) {
        if (dq_dxi) dq_dxi->row(i) = q_j[i].v.template head<p>().transpose();
        dq_dX->row(i) = q_j[i].v.template tail<m>().transpose();
      }
    } else if (dq_dxi) {
      using Jet = ceres::Jet<double, p>;
      std::array<Jet, p> xi_j = seed_jets<Jet, p>(xi, 0);
      std::array<Jet, m> X_j = constant_jets<Jet, m>(X);
      std::array<Jet, n> q_j;
      K::Ikm(xi_j.data(), X_j.data(), q_j.data());
      dq_dxi->resize(n, p);
      for (int i = 0; i < n; ++i) dq_dxi->row(i) = q_j[i].v.transpose();
    }
    return q;
  }

  Eigen::VectorXd dkm(const Eigen::VectorXd& xi, const Eigen::VectorXd& q,
                      const Eigen::VectorXd* X_seed = nullptr,
                      Eigen::MatrixXd* dX_dxi = nullptr) const override {
    internal::check_vector(*this, xi, p, "geometry", nullptr);
    internal::check_vector(*this, q, n, "joint vector", nullptr);
    Eigen::VectorXd seed = X_seed ? *X_seed : Eigen::VectorXd((box_.lower + box_.upper) / 2);
    if (X_seed) internal::check_vector(*this, seed, m, "DKM seed", &pose_names_);
    Eigen::VectorXd X(m);
    if constexpr (requires { K::Dkm(xi.data(), q.data(), seed.data(), X.data()); }) {
      if (const char* why = K::Dkm(xi.data(), q.data(), seed.data(), X.data()))
        internal::throw_no_assembly(*this, q, why);
    } else {
      X = internal::newton_dkm(*this, xi, q, seed);
    }
    if (dX_dxi) {
      // Implicit function theorem on IKM(xi, X(xi)) = q:  dX/dxi = -J^-1 dq/dxi.
      Eigen::MatrixXd dq_dxi;
      ikm(xi, X, &dq_dxi);
      *dX_dxi = -jacobian(xi, X).partialPivLu().solve(dq_dxi);
    }
    return X;
  }

  Eigen::MatrixXd jacobian(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                           Eigen::MatrixXd* dJ_dxi = nullptr,
                           Eigen::MatrixXd* dJ_dX = nullptr) const override {
    check_reachable(xi, X);
    Eigen::Matrix<double, n, m, Eigen::RowMajor> J;
    K::Jacobian(xi.data(), X.data(), J.data());
    if (dJ_dxi || dJ_dX) {
      using Jet = ceres::Jet<double, p + m>;
      std::array<Jet, p> xi_j = seed_jets<Jet, p>(xi, 0);
      std::array<Jet, m> X_j = seed_jets<Jet, m>(X, p);
      std::array<Jet, n * m> J_j;
      K::Jacobian(xi_j.data(), X_j.data(), J_j.data());
      if (dJ_dxi) dJ_dxi->resize(n * m, p);
      if (dJ_dX) dJ_dX->resize(n * m, m);
      for (int k = 0; k < n * m; ++k) {
        if (dJ_dxi) dJ_dxi->row(k) = J_j[k].v.template head<p>().transpose();
        if (dJ_dX) dJ_dX->row(k) = J_j[k].v.template tail<m>().transpose();
      }
    }
    return J;
  }

  std::vector<Rod> legs(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                        std::vector<RodJacobians>* jacobians = nullptr) const override {
    check_reachable(xi, X);
    std::array<double, 6 * r> ends;
    K::RodEnds(xi.data(), X.data(), ends.data());
    std::vector<Rod> rods(r);
    for (int k = 0; k < r; ++k) {
      rods[k].leg = K::RodLeg(k);
      rods[k].A = Eigen::Vector3d(&ends[6 * k]);
      rods[k].B = Eigen::Vector3d(&ends[6 * k + 3]);
      rods[k].radius = K::RodRadius(xi.data(), k);
    }
    if (jacobians) {
      using Jet = ceres::Jet<double, p + m>;
      std::array<Jet, p> xi_j = seed_jets<Jet, p>(xi, 0);
      std::array<Jet, m> X_j = seed_jets<Jet, m>(X, p);
      std::array<Jet, 6 * r> ends_j;
      K::RodEnds(xi_j.data(), X_j.data(), ends_j.data());
      jacobians->assign(r, RodJacobians{Eigen::MatrixXd(6, p), Eigen::MatrixXd(6, m)});
      for (int k = 0; k < r; ++k)
        for (int row = 0; row < 6; ++row) {
          const auto& v = ends_j[6 * k + row].v;
          (*jacobians)[k].dAB_dxi.row(row) = v.template head<p>().transpose();
          (*jacobians)[k].dAB_dX.row(row) = v.template tail<m>().transpose();
        }
    }
    return rods;
  }

  Eigen::Isometry3d end_effector(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                                 Eigen::MatrixXd* dtwist_dX = nullptr,
                                 Eigen::MatrixXd* dtwist_dxi = nullptr) const override {
    check_xi_X(xi, X);
    Eigen::Vector3d p_BE;
    Eigen::Matrix3d R_BE;
    K::EndEffector(xi.data(), X.data(), p_BE.data(), R_BE.data());
    Eigen::Isometry3d X_BE = Eigen::Isometry3d::Identity();
    X_BE.linear() = R_BE;
    X_BE.translation() = p_BE;
    if (dtwist_dX || dtwist_dxi) {
      using Jet = ceres::Jet<double, p + m>;
      std::array<Jet, p> xi_j = seed_jets<Jet, p>(xi, 0);
      std::array<Jet, m> X_j = seed_jets<Jet, m>(X, p);
      std::array<Jet, 3> p_j;
      std::array<Jet, 9> R_j;
      K::EndEffector(xi_j.data(), X_j.data(), p_j.data(), R_j.data());
      // dw = vee(dR R^T): the rotation's derivative, brought to the left.
      Eigen::Matrix<double, 6, p + m> D;
      for (int k = 0; k < 3; ++k) D.row(k) = p_j[k].v.transpose();
      Eigen::Matrix<double, 9, p + m> dR;
      for (int k = 0; k < 9; ++k) dR.row(k) = R_j[k].v.transpose();
      for (int c = 0; c < p + m; ++c) {
        const Eigen::Matrix3d Rdot = Eigen::Map<const Eigen::Matrix3d>(dR.col(c).data());
        const Eigen::Matrix3d W = Rdot * R_BE.transpose();
        D.col(c).template tail<3>() = Eigen::Vector3d(W(2, 1), W(0, 2), W(1, 0));
      }
      if (dtwist_dxi) *dtwist_dxi = D.template leftCols<p>();
      if (dtwist_dX) *dtwist_dX = D.template rightCols<m>();
    }
    return X_BE;
  }

  Eigen::VectorXd pose_from_end_effector(const Eigen::VectorXd& xi, const Eigen::Isometry3d& X_BE,
                                         Eigen::MatrixXd* dX_dtwist = nullptr,
                                         Eigen::MatrixXd* dX_dxi = nullptr) const override {
    internal::check_vector(*this, xi, p, "geometry", nullptr);
    PMCAL_THROW_UNLESS(X_BE.matrix().allFinite(), InputError,
                       "end-effector frame for mechanism '{}' is not finite", name_);
    Eigen::VectorXd X(m);
    const Eigen::Vector3d p_BE = X_BE.translation();
    const Eigen::Matrix3d R_BE = X_BE.linear();
    pose_from_frame<double>(xi.data(), p_BE.data(), R_BE.data(), X.data());
    if (dX_dtwist || dX_dxi) {
      // Jets over (xi, dp, dw) at zero twist: p <- p + dp, R <- exp([dw]x) R.
      using Jet = ceres::Jet<double, p + 6>;
      std::array<Jet, p> xi_j = seed_jets<Jet, p>(xi, 0);
      std::array<Jet, 3> dw, p_j;
      for (int k = 0; k < 3; ++k) {
        p_j[k] = Jet(p_BE[k], p + k);
        dw[k] = Jet(0.0, p + 3 + k);
      }
      std::array<Jet, 9> dR, R_j;
      ceres::AngleAxisToRotationMatrix(dw.data(), dR.data());
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) {
          R_j[3 * c + r] = Jet(0.0);
          for (int k = 0; k < 3; ++k) R_j[3 * c + r] += dR[3 * k + r] * R_BE(k, c);
        }
      std::array<Jet, m> X_j;
      pose_from_frame<Jet>(xi_j.data(), p_j.data(), R_j.data(), X_j.data());
      if (dX_dtwist) dX_dtwist->resize(m, 6);
      if (dX_dxi) dX_dxi->resize(m, p);
      for (int i = 0; i < m; ++i) {
        if (dX_dxi) dX_dxi->row(i) = X_j[i].v.template head<p>().transpose();
        if (dX_dtwist) dX_dtwist->row(i) = X_j[i].v.template tail<6>().transpose();
      }
    }
    return X;
  }

  Eigen::VectorXd pose_periods(const Eigen::VectorXd& xi,
                               Eigen::MatrixXd* dperiod_dxi = nullptr) const override {
    Eigen::VectorXd period = Eigen::VectorXd::Zero(m);
    if (dperiod_dxi) dperiod_dxi->setZero(m, p);
    if constexpr (requires { K::template PosePeriods<double>(nullptr, nullptr); }) {
      internal::check_vector(*this, xi, p, "geometry", nullptr);
      K::PosePeriods(xi.data(), period.data());
      if (dperiod_dxi) {
        using Jet = ceres::Jet<double, p>;
        std::array<Jet, p> xi_j = seed_jets<Jet, p>(xi, 0);
        std::array<Jet, m> period_j;
        K::PosePeriods(xi_j.data(), period_j.data());
        for (int i = 0; i < m; ++i) dperiod_dxi->row(i) = period_j[i].v.transpose();
      }
    }
    return period;
  }

  bool has_jacobian_from_directions() const override {
    return requires(const double* in, double* out) { K::JacobianFromDirections(in, in, out); };
  }

  LegJacobian leg_jacobian() const override {
    if constexpr (requires { K::kLegJacobian; }) {
      static_assert(K::kLegJacobian != LegJacobian::kFromDirections ||
                        requires(const double* in, double* out) { K::JacobianFromDirections(in, in, out); },
                    "a kernel with kLegJacobian = kFromDirections defines JacobianFromDirections");
      return K::kLegJacobian;
    } else {
      return has_jacobian_from_directions() ? LegJacobian::kFromDirections : LegJacobian::kNone;
    }
  }
  std::vector<std::vector<int>> parallel_rod_groups() const override {
    if constexpr (requires { K::ParallelRodGroups(); }) return K::ParallelRodGroups();
    else return {};
  }
  BaseAxisX base_axis_x() const override {
    if constexpr (requires { K::kBaseAxisX; }) return K::kBaseAxisX;
    else return BaseAxisX::kEqualDisplacements;
  }

  Eigen::MatrixXd jacobian_from_directions(const Eigen::VectorXd& xi,
                                           const std::vector<Eigen::Vector3d>& u_B,
                                           Eigen::MatrixXd* dJ_du = nullptr) const override {
    if constexpr (requires(const double* in, double* out) { K::JacobianFromDirections(in, in, out); }) {
      internal::check_vector(*this, xi, p, "geometry", nullptr);
      PMCAL_THROW_UNLESS(static_cast<int>(u_B.size()) == n, InputError,
                         "mechanism '{}' needs {} leg directions, got {}", name_, n, u_B.size());
      std::array<double, 3 * n> u;
      for (int i = 0; i < n; ++i) {
        PMCAL_THROW_UNLESS(u_B[i].allFinite() && u_B[i].norm() > 0.5, InputError,
                           "direction of leg {} for mechanism '{}' is not a unit vector", i + 1, name_);
        for (int k = 0; k < 3; ++k) u[3 * i + k] = u_B[i][k];
      }
      Eigen::Matrix<double, n, m, Eigen::RowMajor> J;
      K::JacobianFromDirections(xi.data(), u.data(), J.data());
      // NaN marks an entry the directions do not determine; an infinity is a singularity.
      PMCAL_THROW_UNLESS(!J.array().isInf().any() && !J.array().isNaN().all(), WorkspaceError,
                         "mechanism '{}': the leg directions give no finite Jacobian (singular)", name_);
      if (dJ_du) {
        using Jet = ceres::Jet<double, 3 * n>;
        std::array<Jet, p> xi_j = constant_jets<Jet, p>(xi);
        std::array<Jet, 3 * n> u_j;
        for (int k = 0; k < 3 * n; ++k) u_j[k] = Jet(u[k], k);
        std::array<Jet, n * m> J_j;
        K::JacobianFromDirections(xi_j.data(), u_j.data(), J_j.data());
        dJ_du->resize(n * m, 3 * n);
        for (int k = 0; k < n * m; ++k)
          dJ_du->row(k) = std::isnan(J_j[k].a) ? Eigen::RowVectorXd::Zero(3 * n)
                                               : Eigen::RowVectorXd(J_j[k].v.transpose());
      }
      return J;
    } else {
      throw InputError(fmt::format(
          "mechanism '{}' cannot write its Jacobian from leg directions alone", name_));
    }
  }

  bool describes_urdf() const override { return DescribesUrdf<K>; }

  UrdfGeometry urdf_geometry(const Eigen::VectorXd& xi, const Eigen::VectorXd& X) const override {
    if constexpr (DescribesUrdf<K>) {
      check_xi_X(xi, X);
      return K::Urdf(xi.data(), X.data());
    } else {
      internal::throw_no_urdf(*this);
    }
  }

  Eigen::VectorXd geometry_from_urdf(const UrdfGeometry& urdf) const override {
    if constexpr (DescribesUrdf<K>) {
      PMCAL_THROW_UNLESS(static_cast<int>(urdf.legs.size()) == n, InputError,
                         "a URDF description of '{}' needs {} legs, it has {}", name_, n,
                         urdf.legs.size());
      // NaN until set: a parameter the kernel forgets to read is reported, not zero.
      Eigen::VectorXd xi = Eigen::VectorXd::Constant(p, std::numeric_limits<double>::quiet_NaN());
      K::FromUrdf(urdf, xi.data());
      internal::check_vector(*this, xi, p, "geometry", nullptr);
      return xi;
    } else {
      internal::throw_no_urdf(*this);
    }
  }

 private:
  template <typename T>
  static void pose_from_frame(const T* xi, const T* p_BE, const T* R_BE, T* X) {
    if constexpr (requires { K::template PoseFromEndEffector<double>(nullptr, nullptr, nullptr, nullptr); }) {
      K::PoseFromEndEffector(xi, p_BE, R_BE, X);
    } else if constexpr (m == 6) {
      for (int k = 0; k < 3; ++k) X[k] = p_BE[k];
      ceres::RotationMatrixToAngleAxis(R_BE, X + 3);
    } else {
      throw InputError(fmt::format(
          "mechanism '{}' does not say how to read its pose from an end-effector frame", K::Name()));
    }
  }

  template <class Jet, int N>
  static std::array<Jet, N> seed_jets(const Eigen::VectorXd& v, int first) {
    std::array<Jet, N> out;
    for (int i = 0; i < N; ++i) out[i] = Jet(v[i], first + i);
    return out;
  }
  template <class Jet, int N>
  static std::array<Jet, N> constant_jets(const Eigen::VectorXd& v) {
    std::array<Jet, N> out;
    for (int i = 0; i < N; ++i) out[i] = Jet(v[i]);
    return out;
  }
  void check_xi_X(const Eigen::VectorXd& xi, const Eigen::VectorXd& X) const {
    internal::check_vector(*this, xi, p, "geometry", nullptr);
    internal::check_vector(*this, X, m, "pose", &pose_names_);
  }
  void check_reachable(const Eigen::VectorXd& xi, const Eigen::VectorXd& X) const {
    check_xi_X(xi, X);
    std::array<double, n> q;
    if (const int leg = K::Ikm(xi.data(), X.data(), q.data()))
      internal::throw_unreachable(*this, X, leg);
  }

  std::string name_;
  std::vector<std::string> pose_names_;
  std::vector<ParameterInfo> info_;
  PoseBox box_;
};

}  // namespace pmcal
