#include "pmcal/core/camera_pose.hpp"

#include <algorithm>

#include <Eigen/Dense>
#include <Eigen/SVD>

#include "pmcal/core/error.hpp"
#include "pmcal/core/so3.hpp"

namespace pmcal {

Setup initial_setup(const MechanismModel& model, const Eigen::VectorXd& xi,
                    const std::vector<const Sample*>& samples) {
  std::vector<Eigen::Isometry3d> X_BE, X_CT;
  for (const Sample* s : samples) {
    if (!s->board) continue;
    X_BE.push_back(model.end_effector(xi, model.dkm(xi, s->q)));
    X_CT.push_back(s->board->X_CT);
  }
  const auto count = static_cast<Eigen::Index>(X_BE.size());
  PMCAL_THROW_UNLESS(count >= 3, InputError,
                     "locating the camera needs at least 3 board poses, got {}", count);
  Setup setup;
  Eigen::Vector3d p_ET = Eigen::Vector3d::Zero();
  // Alternate the two until the board offset settles (linear convergence; noise-free
  // poses are then explained exactly).
  for (int pass = 0; pass < 200; ++pass) {
    const Eigen::Vector3d p_ET_before = p_ET;
    // Rotation: Kabsch between the board origins predicted in R_B and measured in R_C.
    std::vector<Eigen::Vector3d> P(count), Q(count);
    Eigen::Vector3d P_mean = Eigen::Vector3d::Zero(), Q_mean = Eigen::Vector3d::Zero();
    for (Eigen::Index k = 0; k < count; ++k) {
      P[k] = X_BE[k] * p_ET;
      Q[k] = X_CT[k].translation();
      P_mean += P[k] / count;
      Q_mean += Q[k] / count;
    }
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (Eigen::Index k = 0; k < count; ++k) H += (P[k] - P_mean) * (Q[k] - Q_mean).transpose();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
    S(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
    const Eigen::Matrix3d R_CB = svd.matrixV() * S * svd.matrixU().transpose();
    // Translations: p_CT_k = R_CB (p_BE_k + R_BE_k p_ET) + p_CB, linear in (p_CB, p_ET).
    Eigen::MatrixXd A(3 * count, 6);
    Eigen::VectorXd b(3 * count);
    for (Eigen::Index k = 0; k < count; ++k) {
      A.block(3 * k, 0, 3, 3).setIdentity();
      A.block(3 * k, 3, 3, 3) = R_CB * X_BE[k].linear();
      b.segment<3>(3 * k) = Q[k] - R_CB * X_BE[k].translation();
    }
    // Minimum-norm solution: a board offset along a fixed rotation axis and the
    // camera position along it are one unknown (for an I4, both along z_B).
    Eigen::JacobiSVD<Eigen::MatrixXd> lsq(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
    lsq.setThreshold(1e-6);
    const Eigen::VectorXd x = lsq.solve(b);
    p_ET = x.tail<3>();
    setup.X_CB.linear() = R_CB;
    setup.X_CB.translation() = x.head<3>();
    if (pass > 0 && (p_ET - p_ET_before).norm() < 1e-13) break;
  }
  // Board orientation: chordal mean of R_ET_k = R_BE_k^T R_CB^T R_CT_k.
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < count; ++k)
    sum += X_BE[k].linear().transpose() * setup.X_CB.linear().transpose() * X_CT[k].linear();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  setup.X_ET.linear() = svd.matrixU() * S * svd.matrixV().transpose();
  setup.X_ET.translation() = p_ET;
  return setup;
}

namespace {

/// The guard every function locating the camera starts with: each sample has a board
/// pose, and there are at least `needed` of them.
void check_board_samples(const std::vector<const Sample*>& with_boards, std::size_t needed,
                         const char* what) {
  for (const Sample* s : with_boards)
    PMCAL_THROW_UNLESS(s != nullptr && s->board.has_value(), InputError,
                       "{}: sample '{}' has no board pose", what, s ? s->image : std::string("?"));
  PMCAL_THROW_UNLESS(with_boards.size() >= needed, InputError,
                     "{} needs at least {} board poses, got {}", what, needed, with_boards.size());
}

}  // namespace

Setup refine_setup(const MechanismModel& model, const Eigen::VectorXd& xi, Setup setup,
                   const std::vector<const Sample*>& with_boards) {
  check_board_samples(with_boards, 3, "refining the camera pose");
  std::vector<Eigen::Isometry3d> X_BE;
  for (const Sample* s : with_boards) X_BE.push_back(model.end_effector(xi, model.dkm(xi, s->q)));
  const auto n = static_cast<Eigen::Index>(with_boards.size());
  const auto at = [&](const Setup& base, const Eigen::Matrix<double, 12, 1>& d) {
    Setup s = base;
    s.X_CB.linear() = exp_so3(d.segment<3>(0)) * base.X_CB.linear();
    s.X_CB.translation() += d.segment<3>(3);
    s.X_ET.linear() = exp_so3(d.segment<3>(6)) * base.X_ET.linear();
    s.X_ET.translation() += d.segment<3>(9);
    return s;
  };
  const auto residuals = [&](const Setup& s) {
    Eigen::VectorXd r(6 * n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Isometry3d X = s.X_CB * X_BE[static_cast<std::size_t>(k)] * s.X_ET;
      const Eigen::Isometry3d& M = with_boards[static_cast<std::size_t>(k)]->board->X_CT;
      r.segment<3>(6 * k) = 1e3 * (X.translation() - M.translation());
      const Eigen::AngleAxisd e(Eigen::Matrix3d(X.linear() * M.linear().transpose()));
      r.segment<3>(6 * k + 3) = 1e3 * e.angle() * e.axis();
    }
    return r;
  };
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::VectorXd r0 = residuals(setup);
    Eigen::MatrixXd J(6 * n, 12);
    for (int i = 0; i < 12; ++i) {
      Eigen::Matrix<double, 12, 1> d = Eigen::Matrix<double, 12, 1>::Zero();
      d[i] = 1e-7;
      J.col(i) = (residuals(at(setup, d)) - r0) / 1e-7;
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
    svd.setThreshold(1e-8);
    Eigen::Matrix<double, 12, 1> step = -svd.solve(r0);
    // Halve the step until the cost drops.
    bool better = false;
    for (int h = 0; h < 10 && !better; ++h, step /= 2) {
      const Setup next = at(setup, step);
      if (residuals(next).squaredNorm() < r0.squaredNorm()) {
        setup = next;
        better = true;
      }
    }
    if (!better || step.norm() < 1e-12) break;
  }
  return setup;
}

std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> shared_axis_shift(
    const MechanismModel& model, const Eigen::VectorXd& xi, const Setup& setup,
    const std::vector<const Sample*>& with_boards) {
  check_board_samples(with_boards, 2, "the shift along a shared rotation axis");
  const auto count = static_cast<Eigen::Index>(with_boards.size());
  Eigen::MatrixXd A(3 * count, 6);
  for (Eigen::Index k = 0; k < count; ++k) {
    const Eigen::VectorXd X = model.dkm(xi, with_boards[static_cast<std::size_t>(k)]->q);
    A.block(3 * k, 0, 3, 3).setIdentity();
    A.block(3 * k, 3, 3, 3) = setup.X_CB.linear() * model.end_effector(xi, X).linear();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  if (svd.singularValues()(5) > 1e-6 * svd.singularValues()(0)) return std::nullopt;
  const Eigen::Matrix<double, 6, 1> null = svd.matrixV().col(5);
  // Made a unit shift of the base in C, so that the scanned parameter is in metres.
  const double scale = null.head<3>().norm();
  if (scale < 1e-9) return std::nullopt;
  return std::make_pair(Eigen::Vector3d(null.head<3>() / scale),
                        Eigen::Vector3d(null.tail<3>() / scale));
}

Setup resolve_shared_axis(const MechanismModel& model, const Eigen::VectorXd& xi, const Setup& setup,
                          const std::vector<const Sample*>& with_boards,
                          const std::function<double(const Setup&)>& score) {
  const auto shift = shared_axis_shift(model, xi, setup, with_boards);
  if (!shift) return setup;
  const auto& [v, w] = *shift;
  const auto at = [&](double t) {
    Setup s = setup;
    s.X_CB.translation() += t * v;
    s.X_ET.translation() += t * w;
    return s;
  };
  const auto best_in = [&](double centre, double half, double step) {
    double best_t = centre, best = -1.0;
    for (double t = centre - half; t <= centre + half + 1e-12; t += step) {
      const double value = score(at(t));
      if (value > best) {
        best = value;
        best_t = t;
      }
    }
    return best_t;
  };
  const double range = std::max(1.0, setup.X_CB.translation().norm());
  double t = best_in(0.0, range, 1e-2);
  t = best_in(t, 2e-2, 2e-3);
  t = best_in(t, 3e-3, 3e-4);
  return at(t);
}

}  // namespace pmcal
