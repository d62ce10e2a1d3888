#include "pmcal/identification/frame_terms.hpp"

#include <cassert>
#include <utility>

#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "pmcal/core/error.hpp"
#include "pmcal/core/so3.hpp"

namespace pmcal {

namespace {

/// Inverse of the left Jacobian of SO(3): d log(exp(a) exp(e)) / da at a = 0.
Eigen::Matrix3d left_jacobian_inverse(const Eigen::Vector3d& e) {
  const double theta = e.norm();
  const Eigen::Matrix3d K = skew(e);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * K + K * K / 12.0;
  const double c = 1.0 / (theta * theta) - (1 + std::cos(theta)) / (2 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * K + c * K * K;
}

template <typename T>
using Matrix3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

template <typename T>
Matrix3<T> exp_so3(const Vector3<T>& w) {
  Matrix3<T> R;
  ceres::AngleAxisToRotationMatrix(w.data(), R.data());
  return R;
}

/// Twist derivative (dp, dw) of a frame (p, R) of Jets: dw = vee(dR R^T).
template <int N>
Eigen::Matrix<double, 6, N> twist_derivative(const Vector3<ceres::Jet<double, N>>& p,
                                             const Matrix3<ceres::Jet<double, N>>& R) {
  Eigen::Matrix<double, 6, N> D;
  Eigen::Matrix3d R0;
  for (int i = 0; i < 3; ++i) {
    D.row(i) = p[i].v.transpose();
    for (int j = 0; j < 3; ++j) R0(i, j) = R(i, j).a;
  }
  for (int k = 0; k < N; ++k) {
    Eigen::Matrix3d Rdot;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Rdot(i, j) = R(i, j).v[k];
    const Eigen::Matrix3d W = Rdot * R0.transpose();
    D.col(k).template tail<3>() = Eigen::Vector3d(W(2, 1), W(0, 2), W(1, 0));
  }
  return D;
}

/// Whitening W (rows: informative directions) for residuals r = G n, n of covariance S.
Eigen::MatrixXd whitening(const Eigen::MatrixXd& G, const Eigen::MatrixXd& S) {
  const Eigen::MatrixXd cov = G * S * G.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const double top = eig.eigenvalues().maxCoeff();
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < cov.rows(); ++i)
    if (eig.eigenvalues()[i] > 1e-10 * top) keep.push_back(i);
  Eigen::MatrixXd W(static_cast<Eigen::Index>(keep.size()), cov.rows());
  for (std::size_t k = 0; k < keep.size(); ++k)
    W.row(static_cast<Eigen::Index>(k)) =
        eig.eigenvectors().col(keep[k]).transpose() / std::sqrt(eig.eigenvalues()[keep[k]]);
  return W;
}

/// The IKM term's raw residuals [q - IKM(xi, X); p_BE - p_model; log(R_BE R_model^T)]
/// and their Jacobians over xi, the 12 unknowns and the 6 board-noise twists.
struct IkmEvaluation {
  Eigen::VectorXd raw;
  Eigen::MatrixXd d_xi, d_nu, d_noise;
};

IkmEvaluation evaluate_ikm(const MechanismModel& model, const Eigen::VectorXd& xi,
                           const Eigen::VectorXd& nu, const Setup& ref, const Sample& s,
                           bool derivatives) {
  using Jet = ceres::Jet<double, 18>;  // unknowns (12), then the board twist noise (6)
  Eigen::Matrix<Jet, 18, 1> v;
  for (int k = 0; k < 12; ++k) v[k] = Jet(nu[k], k);
  for (int k = 0; k < 6; ++k) v[12 + k] = Jet(0.0, 12 + k);
  const Matrix3<Jet> R_CB = exp_so3<Jet>(v.segment<3>(0)) * ref.X_CB.linear().cast<Jet>();
  const Vector3<Jet> p_CB = ref.X_CB.translation().cast<Jet>() + v.segment<3>(3);
  const Matrix3<Jet> R_ET = exp_so3<Jet>(v.segment<3>(6)) * ref.X_ET.linear().cast<Jet>();
  const Vector3<Jet> p_ET = ref.X_ET.translation().cast<Jet>() + v.segment<3>(9);
  const Matrix3<Jet> R_CT = exp_so3<Jet>(v.segment<3>(15)) * s.board->X_CT.linear().cast<Jet>();
  const Vector3<Jet> p_CT = s.board->X_CT.translation().cast<Jet>() + v.segment<3>(12);
  // X_BE = X_CB^-1 X_CT X_ET^-1.
  const Matrix3<Jet> R_BE = R_CB.transpose() * R_CT * R_ET.transpose();
  const Vector3<Jet> p_BE = R_CB.transpose() * (p_CT - p_CB) - R_BE * p_ET;
  const Eigen::Matrix<double, 6, 18> D = twist_derivative<18>(p_BE, R_BE);

  Eigen::Isometry3d X_BE = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    X_BE.translation()[i] = p_BE[i].a;
    for (int j = 0; j < 3; ++j) X_BE.linear()(i, j) = R_BE(i, j).a;
  }
  Eigen::MatrixXd dX_dtw, dX_dxi, dq_dxi, dm_dX, dm_dxi;
  Eigen::VectorXd X = model.pose_from_end_effector(xi, X_BE, &dX_dtw, &dX_dxi);
  // The frame gives periodic coordinates up to a turn; the joint values choose it.
  Eigen::MatrixXd dperiod_dxi;
  const Eigen::VectorXd period = model.pose_periods(xi, &dperiod_dxi);
  if (period.cwiseAbs().maxCoeff() > 0) {
    const Eigen::VectorXd X_q = model.dkm(xi, s.q, &X);
    for (Eigen::Index j = 0; j < X.size(); ++j) {
      if (period[j] <= 0) continue;
      const double turns = std::round((X_q[j] - X[j]) / period[j]);
      X[j] += turns * period[j];
      dX_dxi.row(j) += turns * dperiod_dxi.row(j);
    }
  }
  const Eigen::VectorXd q = model.ikm(xi, X, derivatives ? &dq_dxi : nullptr);
  const Eigen::Isometry3d X_model = model.end_effector(xi, X, &dm_dX, &dm_dxi);
  const int n = model.num_actuators();
  IkmEvaluation out;
  out.raw.resize(n + 6);
  const Eigen::Vector3d e_w = log_so3(X_BE.linear() * X_model.linear().transpose());
  out.raw << s.q - q, X_BE.translation() - X_model.translation(), e_w;
  if (!derivatives) return out;

  const Eigen::MatrixXd J = model.jacobian(xi, X);
  const Eigen::Matrix3d Jl_inv = left_jacobian_inverse(e_w), Jr_inv = left_jacobian_inverse(-e_w);
  // Raw residuals against a twist of X_BE, and against the geometry; the model's
  // frame follows X, so it moves with both.
  const Eigen::MatrixXd dmodel_dtw = dm_dX * dX_dtw;
  const Eigen::MatrixXd dmodel_dxi = dm_dxi + dm_dX * dX_dxi;
  Eigen::MatrixXd d_tw(n + 6, 6), d_xi(n + 6, xi.size());
  d_tw.topRows(n) = -J * dX_dtw;
  d_tw.middleRows(n, 3) = -dmodel_dtw.topRows(3);
  d_tw.block(n, 0, 3, 3) += Eigen::Matrix3d::Identity();
  d_tw.bottomRows(3) = -Jr_inv * dmodel_dtw.bottomRows(3);
  d_tw.block(n + 3, 3, 3, 3) += Jl_inv;
  d_xi.topRows(n) = -(dq_dxi + J * dX_dxi);
  d_xi.middleRows(n, 3) = -dmodel_dxi.topRows(3);
  d_xi.bottomRows(3) = -Jr_inv * dmodel_dxi.bottomRows(3);
  out.d_xi = d_xi;
  out.d_nu = d_tw * D.leftCols<12>();
  out.d_noise = d_tw * D.rightCols<6>();
  return out;
}

}  // namespace

std::vector<std::string> FrameUnknowns::names() {
  return {"camera_wx", "camera_wy", "camera_wz", "camera_tx", "camera_ty", "camera_tz",
          "board_wx",  "board_wy",  "board_wz",  "board_tx",  "board_ty",  "board_tz"};
}

Setup FrameUnknowns::at(const Eigen::VectorXd& nu) const {
  Setup s = reference;
  s.X_CB.linear() = exp_so3(Eigen::Vector3d(nu.segment<3>(0))) * reference.X_CB.linear();
  s.X_CB.translation() += nu.segment<3>(3);
  s.X_ET.linear() = exp_so3(Eigen::Vector3d(nu.segment<3>(6))) * reference.X_ET.linear();
  s.X_ET.translation() += nu.segment<3>(9);
  return s;
}

std::vector<ResidualBlock> ikm_blocks(const MechanismModel& model, const Eigen::VectorXd& xi,
                                      const FrameUnknowns& unknowns,
                                      const std::vector<const Sample*>& samples) {
  std::vector<ResidualBlock> blocks;
  const Eigen::VectorXd nu0 = Eigen::VectorXd::Zero(12);
  for (const Sample* s : samples) {
    if (!s->board) continue;
    // Weights fixed at the start point: the covariance the board noise gives the residuals.
    const IkmEvaluation start = evaluate_ikm(model, xi, nu0, unknowns.reference, *s, true);
    const Eigen::MatrixXd W = whitening(start.d_noise, board_covariance(*s->board));  // (dp, dw), as the Jet order
    blocks.push_back([&model, ref = unknowns.reference, sample = *s, W](
                         const Eigen::VectorXd& x, const Eigen::VectorXd& nu,
                         Eigen::MatrixXd* dr_dxi, Eigen::MatrixXd* dr_dnu) {
      const IkmEvaluation e = evaluate_ikm(model, x, nu, ref, sample, dr_dxi || dr_dnu);
      if (dr_dxi) *dr_dxi = W * e.d_xi;
      if (dr_dnu) *dr_dnu = W * e.d_nu;
      return Eigen::VectorXd(W * e.raw);
    });
  }
  return blocks;
}

namespace {

/// One rod's residuals against the camera unknowns (6) and its ends A, B in R_B (6).
struct RodEvaluation {
  Eigen::VectorXd r;
  Eigen::MatrixXd d_camera, d_ends;
};

/// The two directions across the measured line that span evaluate_rod's residuals.
std::pair<Eigen::Vector3d, Eigen::Vector3d> across(const RodObservation& obs) {
  const Eigen::Vector3d e1 = obs.u_C.unitOrthogonal();
  return {e1, obs.u_C.cross(e1)};
}

/// Whitening of evaluate_rod's raw residuals (u.e1, u.e2[, offset.e1, offset.e2]):
/// to first order their noise is (-e1.du, -e2.du, e1.dp, e2.dp).
Eigen::MatrixXd rod_whitening(const RodObservation& obs, const std::string& image) {
  const Eigen::Index rows = obs.m_C ? 4 : 2;
  if (!obs.covariance) {
    Eigen::Vector4d w(1 / obs.sigma_u, 1 / obs.sigma_u, 1 / obs.sigma_m, 1 / obs.sigma_m);
    return Eigen::MatrixXd(w.head(rows).asDiagonal());
  }
  const auto [e1, e2] = across(obs);
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(rows, 6);
  E.block<1, 3>(0, 0) = -e1.transpose();
  E.block<1, 3>(1, 0) = -e2.transpose();
  if (rows == 4) {
    E.block<1, 3>(2, 3) = e1.transpose();
    E.block<1, 3>(3, 3) = e2.transpose();
  }
  const Eigen::MatrixXd cov = E * rod_direction_point_covariance(obs) * E.transpose();
  const Eigen::LLT<Eigen::MatrixXd> llt(cov);
  PMCAL_THROW_UNLESS(llt.info() == Eigen::Success, InputError,
                     "image '{}', rod {}: its covariance is not positive definite across the line",
                     image, obs.rod);
  return llt.matrixL().solve(Eigen::MatrixXd::Identity(rows, rows));
}

RodEvaluation evaluate_rod(const Setup& ref, const Eigen::VectorXd& nu, const Eigen::Vector3d& A_B,
                           const Eigen::Vector3d& B_B, const RodObservation& obs,
                           const Eigen::MatrixXd& W) {
  using Jet = ceres::Jet<double, 12>;
  Eigen::Matrix<Jet, 12, 1> v;
  for (int k = 0; k < 6; ++k) v[k] = Jet(nu[k], k);
  for (int k = 0; k < 3; ++k) {
    v[6 + k] = Jet(A_B[k], 6 + k);
    v[9 + k] = Jet(B_B[k], 9 + k);
  }
  const Matrix3<Jet> R_CB = exp_so3<Jet>(v.segment<3>(0)) * ref.X_CB.linear().cast<Jet>();
  const Vector3<Jet> p_CB = ref.X_CB.translation().cast<Jet>() + v.segment<3>(3);
  const Vector3<Jet> A_C = R_CB * v.segment<3>(6) + p_CB;
  const Vector3<Jet> B_C = R_CB * v.segment<3>(9) + p_CB;
  const Vector3<Jet> u = (B_C - A_C).normalized();
  // Two directions orthogonal to the measured u span the direction error.
  const auto [e1, e2] = across(obs);
  std::vector<Jet> r = {u.dot(e1.cast<Jet>()), u.dot(e2.cast<Jet>())};
  if (obs.m_C) {
    // Offset of the measured line's point nearest the camera centre from the predicted line.
    const Eigen::Vector3d p_obs = obs.u_C.cross(*obs.m_C);
    const Vector3<Jet> d = p_obs.cast<Jet>() - A_C;
    const Vector3<Jet> offset = d - d.dot(u) * u;
    r.push_back(offset.dot(e1.cast<Jet>()));
    r.push_back(offset.dot(e2.cast<Jet>()));
  }
  const auto rows = static_cast<Eigen::Index>(r.size());
  assert(W.rows() == rows && W.cols() == rows);
  RodEvaluation out;
  out.r.resize(rows);
  out.d_camera.resize(rows, 6);
  out.d_ends.resize(rows, 6);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const Jet& e = r[static_cast<std::size_t>(i)];
    out.r[i] = e.a;
    out.d_camera.row(i) = e.v.head<6>().transpose();
    out.d_ends.row(i) = e.v.tail<6>().transpose();
  }
  out.r = W * out.r;
  out.d_camera = W * out.d_camera;
  out.d_ends = W * out.d_ends;
  return out;
}

/// Rod `rod` at encoder values q, its ends in R_B; with `dAB_dxi`, their derivative
/// over the geometry at fixed encoder values (d/dxi + d/dX dX/dxi), 6 x p.
Rod rod_at_joints(const MechanismModel& model, const Eigen::VectorXd& xi, const Eigen::VectorXd& q,
                  int rod, const std::string& image, Eigen::MatrixXd* dAB_dxi) {
  Eigen::MatrixXd dX_dxi;
  const Eigen::VectorXd X = model.dkm(xi, q, nullptr, dAB_dxi ? &dX_dxi : nullptr);
  std::vector<RodJacobians> jac;
  const std::vector<Rod> rods = model.legs(xi, X, dAB_dxi ? &jac : nullptr);
  PMCAL_THROW_UNLESS(rod >= 0 && rod < static_cast<int>(rods.size()), InputError,
                     "image '{}': rod {} does not exist (mechanism '{}' has {} rods)", image, rod,
                     model.name(), rods.size());
  if (dAB_dxi) *dAB_dxi = jac[rod].dAB_dxi + jac[rod].dAB_dX * dX_dxi;
  return rods[rod];
}

}  // namespace

std::vector<ResidualBlock> leg_blocks(const MechanismModel& model, const FrameUnknowns& unknowns,
                                      const std::vector<const Sample*>& samples) {
  // One block per rod, so that a robust loss can reject one bad rod, not its image.
  std::vector<ResidualBlock> blocks;
  for (const Sample* s : samples)
    for (const RodObservation& obs : s->rods)
      blocks.push_back([&model, ref = unknowns.reference, q = s->q, image = s->image, obs,
                        W = rod_whitening(obs, s->image)](const Eigen::VectorXd& xi, const Eigen::VectorXd& nu,
                                                Eigen::MatrixXd* dr_dxi, Eigen::MatrixXd* dr_dnu) {
        Eigen::MatrixXd dAB_dxi;
        const Rod rod = rod_at_joints(model, xi, q, obs.rod, image, dr_dxi || dr_dnu ? &dAB_dxi : nullptr);
        const RodEvaluation e = evaluate_rod(ref, nu, rod.A, rod.B, obs, W);
        if (dr_dxi) *dr_dxi = e.d_ends * dAB_dxi;
        if (dr_dnu) {
          dr_dnu->setZero(e.r.size(), nu.size());
          dr_dnu->leftCols(6) = e.d_camera;
        }
        return e.r;
      });
  return blocks;
}

namespace {

/// One rod's row of the twist-space Jacobian (section "Gough-Stewart" of
/// docs/identification.md): the model's (u, B x u) minus the measured one, the
/// observed line put in R_B by the camera unknowns. Derivatives over the camera
/// unknowns (6), the rod ends A, B in R_B (6) and the measurement noise (6:
/// direction, then the line's point nearest the camera centre).
struct LineRowEvaluation {
  Eigen::VectorXd raw;
  Eigen::MatrixXd d_camera, d_ends, d_noise;
};

LineRowEvaluation evaluate_line_row(const Setup& ref, const Eigen::VectorXd& nu,
                                    const Eigen::Vector3d& A_B, const Eigen::Vector3d& B_B,
                                    const RodObservation& obs) {
  using Jet = ceres::Jet<double, 18>;
  Eigen::Matrix<Jet, 18, 1> v;
  for (int k = 0; k < 6; ++k) v[k] = Jet(nu[k], k);
  for (int k = 0; k < 3; ++k) {
    v[6 + k] = Jet(A_B[k], 6 + k);
    v[9 + k] = Jet(B_B[k], 9 + k);
    v[12 + k] = Jet(0.0, 12 + k);
    v[15 + k] = Jet(0.0, 15 + k);
  }
  const Matrix3<Jet> R_CB = exp_so3<Jet>(v.segment<3>(0)) * ref.X_CB.linear().cast<Jet>();
  const Vector3<Jet> p_CB = ref.X_CB.translation().cast<Jet>() + v.segment<3>(3);
  // Measured line: direction u and the point nearest the camera centre, p = u x m.
  const Vector3<Jet> u_C = (obs.u_C.cast<Jet>() + v.segment<3>(12)).normalized();
  const Vector3<Jet> u_B = R_CB.transpose() * u_C;
  // Model row: the rod's Pluecker coordinates about the base origin.
  const Vector3<Jet> u_model = (v.segment<3>(9) - v.segment<3>(6)).normalized();
  std::vector<Jet> r(u_model.data(), u_model.data() + 3);
  for (int k = 0; k < 3; ++k) r[k] -= u_B[k];
  if (obs.m_C) {
    const Vector3<Jet> p_C = obs.u_C.cross(*obs.m_C).cast<Jet>() + v.segment<3>(15);
    const Vector3<Jet> m_B = (R_CB.transpose() * (p_C - p_CB)).cross(u_B);
    const Vector3<Jet> m_model = v.segment<3>(9).cross(u_model);
    for (int k = 0; k < 3; ++k) r.push_back(m_model[k] - m_B[k]);
  }
  LineRowEvaluation out;
  const auto rows = static_cast<Eigen::Index>(r.size());
  out.raw.resize(rows);
  out.d_camera.resize(rows, 6);
  out.d_ends.resize(rows, 6);
  out.d_noise.resize(rows, 6);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const Jet& e = r[static_cast<std::size_t>(i)];
    out.raw[i] = e.a;
    out.d_camera.row(i) = e.v.segment<6>(0).transpose();
    out.d_ends.row(i) = e.v.segment<6>(6).transpose();
    out.d_noise.row(i) = e.v.segment<6>(12).transpose();
  }
  return out;
}

}  // namespace

std::vector<ResidualBlock> line_jacobian_blocks(const MechanismModel& model,
                                                const Eigen::VectorXd& xi_start,
                                                const FrameUnknowns& unknowns,
                                                const std::vector<const Sample*>& samples) {
  std::vector<ResidualBlock> blocks;
  const Eigen::VectorXd nu0 = Eigen::VectorXd::Zero(12);
  for (const Sample* s : samples) {
    if (s->rods.empty()) continue;
    // Weights fixed where the estimation starts: the nominal model at the reference setup.
    std::vector<Rod> rods;
    try {
      rods = model.legs(xi_start, model.dkm(xi_start, s->q));
    } catch (const WorkspaceError&) {
      continue;  // the start geometry does not assemble at q: the image is left out
    }
    for (const RodObservation& obs : s->rods) {
      PMCAL_THROW_UNLESS(obs.rod >= 0 && obs.rod < static_cast<int>(rods.size()), InputError,
                         "image '{}': rod {} does not exist (mechanism '{}' has {} rods)", s->image,
                         obs.rod, model.name(), rods.size());
      const LineRowEvaluation start =
          evaluate_line_row(unknowns.reference, nu0, rods[obs.rod].A, rods[obs.rod].B, obs);
      const Eigen::MatrixXd W = whitening(start.d_noise, rod_direction_point_covariance(obs));
      blocks.push_back([&model, ref = unknowns.reference, q = s->q, image = s->image, obs, W](
                           const Eigen::VectorXd& xi, const Eigen::VectorXd& nu,
                           Eigen::MatrixXd* dr_dxi, Eigen::MatrixXd* dr_dnu) {
        Eigen::MatrixXd dAB_dxi;
        const Rod rod = rod_at_joints(model, xi, q, obs.rod, image, dr_dxi || dr_dnu ? &dAB_dxi : nullptr);
        const LineRowEvaluation e = evaluate_line_row(ref, nu, rod.A, rod.B, obs);
        if (dr_dxi) *dr_dxi = W * e.d_ends * dAB_dxi;
        if (dr_dnu) {
          dr_dnu->setZero(W.rows(), nu.size());
          dr_dnu->leftCols(6) = W * e.d_camera;
        }
        return Eigen::VectorXd(W * e.raw);
      });
    }
  }
  return blocks;
}

}  // namespace pmcal
