#include "pmcal/identification/jacobian_method.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/ranges.h>

#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "pmcal/core/error.hpp"
#include "pmcal/core/so3.hpp"

namespace pmcal {

namespace {

void require_boards(const std::vector<const Sample*>& samples, const char* set) {
  int boards = 0;
  for (const Sample* s : samples) boards += s->board.has_value();
  PMCAL_THROW_UNLESS(boards >= 2, InputError,
                     "the base axes need at least two board poses in the '{}' set, got {}", set,
                     boards);
}

}  // namespace

BaseAxes estimate_base_axes(const MechanismModel& model, const Eigen::VectorXd& xi_nominal,
                            const std::vector<const Sample*>& rotations,
                            const std::vector<const Sample*>& translations,
                            int rotation_coordinate, const Eigen::Matrix3d* R_CB_fallback) {
  require_boards(rotations, "base_rotation");
  if (!R_CB_fallback) require_boards(translations, "base_translation");
  const PoseBox box = model.workspace_box();
  const Eigen::VectorXd c = model.jacobian(xi_nominal, (box.lower + box.upper) / 2).col(rotation_coordinate);

  // z_B: principal axis of the rotations between consecutive board poses,
  // log(R_k R_k-1^T) = (theta_k - theta_k-1) z_B (consecutive, so that no step
  // wraps past pi).
  const Sample* previous = nullptr;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  std::vector<std::pair<Eigen::Vector3d, double>> axes;  // rotation vector, joint-space angle
  for (const Sample* s : rotations) {
    if (!s->board) continue;
    if (previous) {
      const Eigen::Vector3d w =
          log_so3(s->board->X_CT.linear() * previous->board->X_CT.linear().transpose());
      scatter += w * w.transpose();
      axes.emplace_back(w, c.dot(s->q - previous->q));
    }
    previous = s;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  PMCAL_THROW_UNLESS(eig.eigenvalues()[2] > 1e-12, InputError,
                     "the 'base_rotation' set does not rotate the board: z_B is undetermined");
  Eigen::Vector3d z = eig.eigenvectors().col(2);
  double sign = 0;
  for (const auto& [w, dtheta] : axes) sign += w.dot(z) * dtheta;
  if (sign < 0) z = -z;

  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  if (R_CB_fallback) {
    // Equal displacements do not move along x_B (an H4's run along z_B): x_B from the
    // camera pose estimated with the nominal geometry, refined later with the geometry.
    x = R_CB_fallback->col(0);
  } else {
    // x_B: least-squares direction of board travel against the common actuator displacement.
    Eigen::Vector3d p_mean = Eigen::Vector3d::Zero();
    double d_mean = 0;
    std::vector<std::pair<Eigen::Vector3d, double>> travel;
    for (const Sample* s : translations) {
      if (!s->board) continue;
      travel.emplace_back(s->board->X_CT.translation(), s->q.mean());
      p_mean += travel.back().first;
      d_mean += travel.back().second;
    }
    p_mean /= static_cast<double>(travel.size());
    d_mean /= static_cast<double>(travel.size());
    double dd = 0;
    for (const auto& [p, d] : travel) {
      x += (d - d_mean) * (p - p_mean);
      dd += (d - d_mean) * (d - d_mean);
    }
    PMCAL_THROW_UNLESS(dd > 1e-12 && x.norm() > 1e-9, InputError,
                       "the 'base_translation' set does not move the actuators: x_B is undetermined");
    x.normalize();
  }

  BaseAxes out;
  out.refine = R_CB_fallback != nullptr;
  out.axes_angle_error = std::abs(std::asin(std::clamp(x.dot(z), -1.0, 1.0)));
  x = (x - x.dot(z) * z).normalized();
  out.R_CB << x, z.cross(x), z;
  return out;
}

std::vector<MeasuredJacobian> measure_jacobians(const MechanismModel& model,
                                                const Eigen::VectorXd& xi_nominal,
                                                const BaseAxes& axes,
                                                const std::vector<const Sample*>& samples) {
  PMCAL_THROW_UNLESS(model.has_jacobian_from_directions(), InputError,
                     "the Jacobian method needs a mechanism that writes its Jacobian from leg "
                     "directions; '{}' does not",
                     model.name());
  const int n = model.num_actuators();
  const PoseBox box = model.workspace_box();
  const std::vector<Rod> rods = model.legs(xi_nominal, (box.lower + box.upper) / 2);
  // A leg seen in no rod of an image gets a stand-in direction (its nominal one at the
  // workspace centre); only the entries of J that do not depend on it are kept, so each
  // measured leg's rows count on their own (I4, eq. 4: row i is leg i's).
  std::vector<Eigen::Vector3d> stand_in(n, Eigen::Vector3d::UnitX());
  for (const Rod& rod : rods) stand_in[rod.leg] = (rod.B - rod.A).normalized();
  std::vector<int> unseen(n, 0);  // images in which each leg was not measured
  std::vector<MeasuredJacobian> out;
  for (const Sample* s : samples) {
    // The rods of each leg, in the base frame, combined by their direction covariances
    // (a rod is better known across the image than in depth).
    std::vector<std::vector<const RodObservation*>> of_leg(n);
    std::vector<Eigen::Vector3d> sum(n, Eigen::Vector3d::Zero());
    for (const RodObservation& r : s->rods) {
      PMCAL_THROW_UNLESS(r.rod >= 0 && r.rod < static_cast<int>(rods.size()), InputError,
                         "image '{}': rod {} does not exist (mechanism '{}' has {} rods)", s->image,
                         r.rod, model.name(), rods.size());
      const int leg = rods[r.rod].leg;
      of_leg[leg].push_back(&r);
      sum[leg] += axes.R_CB.transpose() * r.u_C;
    }
    std::vector<Eigen::Vector3d> u(n);
    Eigen::MatrixXd cov_u = Eigen::MatrixXd::Zero(3 * n, 3 * n);
    std::vector<bool> seen(n, false);
    for (int i = 0; i < n; ++i) {
      seen[i] = !of_leg[i].empty();
      if (!seen[i]) {
        ++unseen[i];
        u[i] = stand_in[i];
        continue;
      }
      // In the plane across the mean direction: information-weighted mean of the rods.
      const Eigen::Vector3d mean = sum[i].normalized();
      const Eigen::Vector3d e1 = mean.unitOrthogonal(), e2 = mean.cross(e1);
      Eigen::Matrix<double, 2, 3> E;
      E << e1.transpose(), e2.transpose();
      Eigen::Matrix2d information = Eigen::Matrix2d::Zero();
      Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
      for (const RodObservation* r : of_leg[i]) {
        const Eigen::Matrix3d cov_C = rod_direction_point_covariance(*r).topLeftCorner<3, 3>();
        const Eigen::Matrix2d C = E * axes.R_CB.transpose() * cov_C * axes.R_CB * E.transpose();
        const Eigen::Matrix2d C_inv = C.inverse();
        information += C_inv;
        weighted += C_inv * (E * axes.R_CB.transpose() * r->u_C);
      }
      const Eigen::Matrix2d cov_leg = information.inverse();
      PMCAL_THROW_UNLESS(cov_leg.allFinite(), InputError,
                         "image '{}': the direction covariance of leg {}'s rods is singular",
                         s->image, i + 1);
      u[i] = (mean + E.transpose() * (cov_leg * weighted)).normalized();
      cov_u.block<3, 3>(3 * i, 3 * i) = E.transpose() * cov_leg * E;
    }
    if (std::none_of(seen.begin(), seen.end(), [](bool b) { return b; })) continue;
    Eigen::MatrixXd dJ_du;
    const Eigen::MatrixXd J = model.jacobian_from_directions(xi_nominal, u, &dJ_du);
    MeasuredJacobian m;
    m.q = s->q;
    if (axes.refine) {
      for (const Eigen::Vector3d& u_B : u) m.u_C.push_back(axes.R_CB * u_B);
      m.R_CB = axes.R_CB;
      m.xi_nominal = xi_nominal;
    }
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Jr = J;
    // The entries the measured directions determine: finite, not constants of the
    // mechanism, and free of any unmeasured leg's stand-in.
    for (int k = 0; k < dJ_du.rows(); ++k) {
      if (!std::isfinite(Jr.data()[k]) || dJ_du.row(k).cwiseAbs().maxCoeff() == 0) continue;
      bool measured = true;
      for (int i = 0; i < n; ++i)
        measured = measured && (seen[i] || dJ_du.block(k, 3 * i, 1, 3).cwiseAbs().maxCoeff() == 0);
      if (measured) m.entries.push_back(k);
    }
    if (m.entries.empty()) continue;  // every entry needs a leg this image did not measure
    m.J_image.resize(static_cast<Eigen::Index>(m.entries.size()));
    Eigen::MatrixXd G(m.entries.size(), dJ_du.cols());
    for (std::size_t e = 0; e < m.entries.size(); ++e) {
      m.J_image[static_cast<Eigen::Index>(e)] = Jr.data()[m.entries[e]];
      G.row(static_cast<Eigen::Index>(e)) = dJ_du.row(m.entries[e]);
    }
    const Eigen::MatrixXd cov = G * cov_u * G.transpose();
    const Eigen::LLT<Eigen::MatrixXd> llt(cov);
    PMCAL_THROW_UNLESS(llt.info() == Eigen::Success, NumericalError,
                       "image '{}': the covariance of the measured Jacobian is singular", s->image);
    m.W = llt.matrixL().solve(Eigen::MatrixXd::Identity(cov.rows(), cov.cols()));
    out.push_back(std::move(m));
  }
  if (out.empty() && !samples.empty()) {
    std::vector<std::string> missing;
    for (int i = 0; i < n; ++i)
      if (unseen[i] > 0) missing.push_back(fmt::format("leg {} in {}", i + 1, unseen[i]));
    throw InputError(fmt::format(
        "the Jacobian method has nothing to use in the {} image(s) of the '{}' set: no entry of "
        "J comes from the legs each image measured (legs not measured: {})",
        samples.size(), samples.front()->set, fmt::join(missing, ", ")));
  }
  return out;
}

bool jacobian_rows_are_leg_lines(const MechanismModel& model, const Eigen::VectorXd& xi) {
  const int n = model.num_actuators();
  const PoseBox box = model.workspace_box();
  const Eigen::VectorXd centre = (box.lower + box.upper) / 2;
  // The centre and two poses between it and the box corners, where they are reached.
  int checked = 0;
  for (const double t : {0.0, 0.3, -0.2}) {
    const Eigen::VectorXd X = centre + t * (box.upper - box.lower) / 2;
    Eigen::MatrixXd J, dtwist_dX;
    std::vector<Rod> rods;
    Eigen::Isometry3d X_BE;
    try {
      J = model.jacobian(xi, X);
      rods = model.legs(xi, X);
      X_BE = model.end_effector(xi, X, &dtwist_dX);
    } catch (const Error&) {
      continue;
    }
    if (static_cast<int>(rods.size()) != n) return false;
    for (int i = 0; i < n; ++i) {
      if (rods[i].leg != i) return false;
      // dq_i = u . dB_i, dB_i = dp + dw x (B_i - p_BE): the row (u, (B_i - p_BE) x u) in twists.
      const Eigen::Vector3d u = (rods[i].B - rods[i].A).normalized();
      Eigen::Matrix<double, 1, 6> line;
      line << u.transpose(), (rods[i].B - X_BE.translation()).cross(u).transpose();
      const Eigen::RowVectorXd row = line * dtwist_dX;
      if ((row - J.row(i)).cwiseAbs().maxCoeff() > 1e-9 * (1 + J.row(i).cwiseAbs().maxCoeff()))
        return false;
    }
    ++checked;
  }
  return checked > 0;
}

namespace {

/// J_image[entries] with the base axes exp([w]x) R_CB, and its derivative over w.
Eigen::VectorXd rotated_image(const MechanismModel& model, const MeasuredJacobian& m,
                              const Eigen::Vector3d& w, Eigen::MatrixXd* dJ_dw) {
  using Jet = ceres::Jet<double, 3>;
  const Eigen::Matrix<Jet, 3, 1> w_j(Jet(w[0], 0), Jet(w[1], 1), Jet(w[2], 2));
  Eigen::Matrix<Jet, 3, 3> R;
  ceres::AngleAxisToRotationMatrix(w_j.data(), R.data());
  const Eigen::Matrix<Jet, 3, 3> R_CB = R * m.R_CB.cast<Jet>();
  const std::size_t n = m.u_C.size();
  std::vector<Eigen::Vector3d> u_B(n);
  Eigen::MatrixXd du_dw(3 * n, 3);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<Jet, 3, 1> u = R_CB.transpose() * m.u_C[i].cast<Jet>();
    for (int k = 0; k < 3; ++k) {
      u_B[i][k] = u[k].a;
      du_dw.row(static_cast<Eigen::Index>(3 * i) + k) = u[k].v.transpose();
    }
  }
  Eigen::MatrixXd dJ_du;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J =
      model.jacobian_from_directions(m.xi_nominal, u_B, &dJ_du);
  const auto count = static_cast<Eigen::Index>(m.entries.size());
  Eigen::VectorXd out(count);
  dJ_dw->resize(count, 3);
  for (Eigen::Index e = 0; e < count; ++e) {
    out[e] = J.data()[m.entries[static_cast<std::size_t>(e)]];
    dJ_dw->row(e) = dJ_du.row(m.entries[static_cast<std::size_t>(e)]) * du_dw;
  }
  return out;
}

}  // namespace

Eigen::VectorXd jacobian_residuals(const MechanismModel& model, const Eigen::VectorXd& xi,
                                   const MeasuredJacobian& measured, Eigen::MatrixXd* dr_dxi,
                                   const Eigen::VectorXd* nu, Eigen::MatrixXd* dr_dnu) {
  Eigen::MatrixXd dX_dxi, dJ_dxi, dJ_dX;
  const Eigen::VectorXd X = model.dkm(xi, measured.q, nullptr, dr_dxi ? &dX_dxi : nullptr);
  const Eigen::MatrixXd J = model.jacobian(xi, X, dr_dxi ? &dJ_dxi : nullptr, dr_dxi ? &dJ_dX : nullptr);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Jr = J;
  const auto count = static_cast<Eigen::Index>(measured.entries.size());
  Eigen::VectorXd J_image = measured.J_image;
  Eigen::MatrixXd dJimage_dw;
  const bool follow = nu && !measured.u_C.empty();
  if (follow) J_image = rotated_image(model, measured, nu->head<3>(), &dJimage_dw);
  if (dr_dnu) {
    dr_dnu->setZero(count, nu ? nu->size() : 12);
    if (follow) dr_dnu->leftCols(3) = -measured.W * dJimage_dw;
  }
  Eigen::VectorXd e(count);
  for (Eigen::Index i = 0; i < count; ++i) e[i] = Jr.data()[measured.entries[i]] - J_image[i];
  if (dr_dxi) {
    // The model's J at fixed encoder values: dJ/dxi + dJ/dX dX/dxi.
    const Eigen::MatrixXd total = dJ_dxi + dJ_dX * dX_dxi;
    Eigen::MatrixXd rows(count, xi.size());
    for (Eigen::Index i = 0; i < count; ++i) rows.row(i) = total.row(measured.entries[i]);
    *dr_dxi = measured.W * rows;
  }
  return measured.W * e;
}

std::vector<ResidualBlock> jacobian_blocks(const MechanismModel& model,
                                           std::vector<MeasuredJacobian> measured) {
  std::vector<ResidualBlock> blocks;
  for (MeasuredJacobian& m : measured)
    blocks.push_back([&model, m = std::move(m)](const Eigen::VectorXd& xi, const Eigen::VectorXd& nu,
                                                Eigen::MatrixXd* dr_dxi, Eigen::MatrixXd* dr_dnu) {
      return jacobian_residuals(model, xi, m, dr_dxi, &nu, dr_dnu);
    });
  return blocks;
}

}  // namespace pmcal
