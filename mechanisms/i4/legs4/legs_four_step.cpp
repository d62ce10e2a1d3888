#include "legs_four_step.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>

#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

constexpr int kLegs = 4;
/// Encoder values closer than this (m) are the same locked value.
constexpr double kLockTolerance = 1e-6;
/// Lines whose directions span less than this (rad, roughly) do not determine a point.
constexpr double kMinLineSpread = 1e-4;

/// A line of C: unit direction u and its point nearest the origin p = u x m.
struct Line {
  Eigen::Vector3d u, p;
};

Line line_of(const RodObservation& rod, const Sample& sample, std::string_view set) {
  PMCAL_THROW_UNLESS(rod.m_C.has_value(), InputError,
                     "set '{}', image '{}': rod {} has no line position (moment m_C); the "
                     "four-step legs method needs the lines in 3D",
                     set, sample.image, rod.rod);
  const double n = rod.u_C.norm();
  PMCAL_THROW_UNLESS(std::isfinite(n) && n > 0.5 && rod.m_C->allFinite(), InputError,
                     "set '{}', image '{}': rod {} has a non-finite or non-unit direction", set,
                     sample.image, rod.rod);
  const Eigen::Vector3d u = rod.u_C / n;
  return {u, u.cross(*rod.m_C)};
}

/// The point minimising the sum of squared distances to `lines`:
/// sum (I - u u^T) x = sum (I - u u^T) p.
Eigen::Vector3d intersect(const std::vector<Line>& lines, const std::string& what,
                          double* sum_sq_distance) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Line& l : lines) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - l.u * l.u.transpose();
    M += P;
    b += P * l.p;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(M);
  const double n = static_cast<double>(lines.size());
  PMCAL_THROW_UNLESS(eig.eigenvalues()[0] / n > kMinLineSpread * kMinLineSpread, InputError,
                     "{}: the {} rod lines are (nearly) parallel (smallest eigenvalue of "
                     "sum(I - u u^T) / n = {:.3g}) and do not determine the joint: move the "
                     "end-effector more while the actuator is locked",
                     what, lines.size(), eig.eigenvalues()[0] / n);
  const Eigen::Vector3d x = eig.eigenvectors() * (eig.eigenvalues().cwiseInverse().asDiagonal() *
                                                  (eig.eigenvectors().transpose() * b));
  for (const Line& l : lines)
    *sum_sq_distance +=
        ((Eigen::Matrix3d::Identity() - l.u * l.u.transpose()) * (x - l.p)).squaredNorm();
  return x;
}

/// Rods of each leg, from the model at the workspace centre.
std::array<std::vector<int>, kLegs> rods_per_leg(const MechanismModel& model,
                                                 const ParameterSet& nominal) {
  const PoseBox box = model.workspace_box();
  const Eigen::VectorXd X = (box.lower + box.upper) / 2;
  std::array<std::vector<int>, kLegs> out;
  const std::vector<Rod> rods = model.legs(nominal.values(), X);
  for (std::size_t k = 0; k < rods.size(); ++k) {
    assert(rods[k].leg >= 0 && rods[k].leg < kLegs);
    out[static_cast<std::size_t>(rods[k].leg)].push_back(static_cast<int>(k));
  }
  return out;
}

/// The observation of rod `rod` in `sample`, or null.
const RodObservation* find_rod(const Sample& sample, int rod) {
  for (const RodObservation& r : sample.rods)
    if (r.rod == rod) return &r;
  return nullptr;
}

struct Step1 {
  Eigen::Vector3d x_B;
  std::vector<Eigen::Vector3d> A0;
  std::vector<std::vector<double>> q;
  std::vector<std::vector<Eigen::Vector3d>> A;
  double joint_rms = 0;
};

Step1 step1(const MechanismModel& model, const std::vector<Sample>& samples,
            const std::array<std::vector<int>, kLegs>& leg_rods) {
  Step1 out;
  std::vector<Eigen::Vector3d> slopes;
  double sum_sq = 0;
  int lines_used = 0;
  for (int i = 0; i < kLegs; ++i) {
    const std::string set = locked_set_name(i + 1);
    const std::vector<const Sample*> locked = select(samples, set);
    PMCAL_THROW_UNLESS(!locked.empty(), InputError,
                       "set '{}' is missing: step 1 of the four-step legs method needs actuator "
                       "{} locked at two encoder values while the end-effector moves",
                       set, i + 1);
    // Group by the locked encoder value.
    std::vector<const Sample*> sorted = locked;
    for (const Sample* s : sorted)
      PMCAL_THROW_UNLESS(s->q.size() == model.num_actuators() && std::isfinite(s->q[i]), InputError,
                         "set '{}', image '{}': {} encoder values, expected {} finite ones", set,
                         s->image, s->q.size(), model.num_actuators());
    std::stable_sort(sorted.begin(), sorted.end(),
                     [i](const Sample* a, const Sample* b) { return a->q[i] < b->q[i]; });
    std::vector<std::vector<const Sample*>> groups;
    for (const Sample* s : sorted) {
      if (groups.empty() || s->q[i] - groups.back().front()->q[i] > kLockTolerance)
        groups.emplace_back();
      groups.back().push_back(s);
    }
    PMCAL_THROW_UNLESS(
        groups.size() >= 2, InputError,
        "set '{}': actuator {} is locked at a single value (q_{} = {:.6f} m); step 1 "
        "needs two or more locked values to find the actuator axis x_B",
        set, i + 1, i + 1, groups.front().front()->q[i]);
    std::vector<double> qs;
    std::vector<Eigen::Vector3d> As;
    for (const auto& group : groups) {
      double q_mean = 0;
      for (const Sample* s : group) q_mean += s->q[i];
      q_mean /= static_cast<double>(group.size());
      PMCAL_THROW_UNLESS(
          group.size() >= 2, InputError,
          "set '{}': actuator {} locked at q_{} = {:.6f} m has {} pose (image '{}'); "
          "each locked value needs at least 2 poses to intersect the rod lines",
          set, i + 1, i + 1, q_mean, group.size(), group.front()->image);
      Eigen::Vector3d A = Eigen::Vector3d::Zero();
      for (const int rod : leg_rods[static_cast<std::size_t>(i)]) {
        std::vector<Line> lines;
        for (const Sample* s : group)
          if (const RodObservation* r = find_rod(*s, rod)) lines.push_back(line_of(*r, *s, set));
        const std::string what =
            fmt::format("set '{}', q_{} = {:.6f} m, rod {}", set, i + 1, q_mean, rod);
        PMCAL_THROW_UNLESS(lines.size() >= 2, InputError,
                           "{}: observed in {} pose(s); at least 2 are needed", what, lines.size());
        A += intersect(lines, what, &sum_sq);
        lines_used += static_cast<int>(lines.size());
      }
      A /= static_cast<double>(leg_rods[static_cast<std::size_t>(i)].size());
      qs.push_back(q_mean);
      As.push_back(A);
    }
    // A(q) = A(0) + q d: least squares over the locked values.
    double qm = 0;
    Eigen::Vector3d Am = Eigen::Vector3d::Zero();
    for (std::size_t g = 0; g < qs.size(); ++g) {
      qm += qs[g];
      Am += As[g];
    }
    qm /= static_cast<double>(qs.size());
    Am /= static_cast<double>(qs.size());
    double sqq = 0;
    Eigen::Vector3d sqA = Eigen::Vector3d::Zero();
    for (std::size_t g = 0; g < qs.size(); ++g) {
      sqq += (qs[g] - qm) * (qs[g] - qm);
      sqA += (qs[g] - qm) * (As[g] - Am);
    }
    slopes.push_back(sqA / sqq);
    out.q.push_back(qs);
    out.A.push_back(As);
  }
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& d : slopes) {
    PMCAL_THROW_UNLESS(d.norm() > 0.5 && d.norm() < 2.0, InputError,
                       "step 1: a joint centre moves {:.4g} m per metre of encoder travel; "
                       "expected about 1 (are the locked sets labelled with the right actuator?)",
                       d.norm());
    x += d.normalized();
  }
  out.x_B = x.normalized();
  for (int i = 0; i < kLegs; ++i) {
    Eigen::Vector3d A0 = Eigen::Vector3d::Zero();
    for (std::size_t g = 0; g < out.q[i].size(); ++g) A0 += out.A[i][g] - out.q[i][g] * out.x_B;
    out.A0.push_back(A0 / static_cast<double>(out.q[i].size()));
  }
  out.joint_rms = std::sqrt(sum_sq / std::max(lines_used, 1));
  return out;
}

/// Eq. (9)-(10): p = (q02, q03, q04, H) from the six dot products of V.
Eigen::Vector4d step2(const std::array<Eigen::Vector3d, 3>& V, const Eigen::Vector3d& x_B,
                      const Eigen::Vector3d& y_B, double* rms) {
  constexpr std::array<std::array<int, 2>, 6> kPairs = {
      {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}}};
  Eigen::Matrix<double, 6, 1> measured;
  for (int k = 0; k < 6; ++k) measured[k] = V[kPairs[k][0]].dot(V[kPairs[k][1]]);
  const auto model = [&](const Eigen::Vector4d& p, Eigen::Matrix<double, 6, 4>* J) {
    const double a = p[0], b = p[1], c = p[2], h = p[3];
    Eigen::Matrix<double, 6, 1> r;
    r << a * a, a * b, a * c, b * b + 4 * h * h, b * c + 4 * h * h, c * c + 4 * h * h;
    if (J) {
      *J << 2 * a, 0, 0, 0,    //
          b, a, 0, 0,          //
          c, 0, a, 0,          //
          0, 2 * b, 0, 8 * h,  //
          0, c, b, 8 * h,      //
          0, 0, 2 * c, 8 * h;
    }
    return Eigen::Matrix<double, 6, 1>(r - measured);
  };
  // Start: the projections on the step-1 axes.
  Eigen::Vector4d p(V[0].dot(x_B), V[1].dot(x_B), V[2].dot(x_B),
                    (V[1].dot(y_B) + V[2].dot(y_B)) / 4);
  for (int it = 0; it < 100; ++it) {
    Eigen::Matrix<double, 6, 4> J;
    const Eigen::Matrix<double, 6, 1> r = model(p, &J);
    const Eigen::Vector4d step = (J.transpose() * J).ldlt().solve(-J.transpose() * r);
    PMCAL_THROW_UNLESS(
        step.allFinite(), NumericalError,
        "step 2 (eq. 9): Gauss-Newton step is not finite (V = {:.4g}, {:.4g}, {:.4g} m)",
        V[0].norm(), V[1].norm(), V[2].norm());
    p += step;
    if (step.norm() < 1e-15 * (1 + p.norm())) break;
  }
  const Eigen::Matrix<double, 6, 1> r = model(p, nullptr);
  PMCAL_THROW_UNLESS(r.allFinite(), NumericalError, "step 2 (eq. 9): residuals are not finite");
  *rms = std::sqrt(r.squaredNorm() / 6);
  p[3] = std::abs(p[3]);
  return p;
}

/// Minimiser of F(L) = sum_t (c0 + c1 L + c2 L^2)^2 over L > 0: among the real
/// roots of F'(L) (a cubic), polished by Newton.
double minimise_quartic(const std::vector<Eigen::Vector3d>& c, double* F_min) {
  const auto F = [&](double L) {
    double s = 0;
    for (const auto& t : c) s += std::pow(t[0] + t[1] * L + t[2] * L * L, 2);
    return s;
  };
  // F'/2 = sum (c0 + c1 L + c2 L^2)(c1 + 2 c2 L) = a0 + a1 L + a2 L^2 + a3 L^3.
  double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
  for (const auto& t : c) {
    a0 += t[0] * t[1];
    a1 += t[1] * t[1] + 2 * t[0] * t[2];
    a2 += 3 * t[1] * t[2];
    a3 += 2 * t[2] * t[2];
  }
  PMCAL_THROW_UNLESS(a3 > 0 && std::isfinite(a0 + a1 + a2 + a3), InputError,
                     "step 3 (eq. 11): the leg directions do not change between the "
                     "identification poses, so L is not determined");
  Eigen::Matrix3d companion;
  companion << -a2 / a3, -a1 / a3, -a0 / a3, 1, 0, 0, 0, 1, 0;
  const Eigen::EigenSolver<Eigen::Matrix3d> eig(companion, false);
  double best = std::numeric_limits<double>::quiet_NaN();
  double best_F = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    double L = eig.eigenvalues()[k].real();
    for (int it = 0; it < 50; ++it) {
      const double d1 = a0 + L * (a1 + L * (a2 + L * a3));
      const double d2 = a1 + L * (2 * a2 + L * 3 * a3);
      if (!(d2 > 0)) break;
      const double step = d1 / d2;
      L -= step;
      if (std::abs(step) < 1e-15 * (1 + std::abs(L))) break;
    }
    const double d2 = a1 + L * (2 * a2 + L * 3 * a3);
    if (L > 0 && d2 >= 0 && F(L) < best_F) {
      best = L;
      best_F = F(L);
    }
  }
  PMCAL_THROW_UNLESS(std::isfinite(best), NumericalError,
                     "step 3 (eq. 11): F'_2(L) has no minimum at a positive L");
  *F_min = best_F;
  return best;
}

}  // namespace

FourStepResult legs_four_step(const MechanismModel& model, const ParameterSet& nominal,
                              const std::vector<Sample>& samples) {
  PMCAL_THROW_UNLESS(model.name() == "i4", InputError,
                     "the four-step legs method (Renaud et al. 2004, IV.A.2) is written for the "
                     "I4 only; mechanism '{}' is not supported",
                     model.name());
  PMCAL_THROW_UNLESS(nominal.size() == model.parameter_info().size(), InputError,
                     "the nominal geometry has {} parameters, mechanism '{}' has {}",
                     nominal.size(), model.name(), model.parameter_info().size());
  const auto leg_rods = rods_per_leg(model, nominal);

  FourStepResult result;
  // Step 1: joint centres and the actuator axis.
  const Step1 s1 = step1(model, samples, leg_rods);
  result.x_B_C = s1.x_B;
  result.A0_C = s1.A0;
  result.locked_q = s1.q;
  result.locked_A_C = s1.A;
  result.joint_residual = s1.joint_rms;

  // Identification poses and their leg directions (mean of each leg's rods).
  const std::string id_set(sets::kIdentification);
  const std::vector<const Sample*> id = select(samples, id_set);
  PMCAL_THROW_UNLESS(id.size() >= 2, InputError,
                     "set '{}' has {} pose(s): steps 3 and 4 of the four-step legs method need at "
                     "least 2",
                     id_set, id.size());
  std::vector<std::array<Eigen::Vector3d, kLegs>> u(id.size());
  Eigen::Vector3d u_sum = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < id.size(); ++k) {
    PMCAL_THROW_UNLESS(id[k]->q.size() == model.num_actuators() && id[k]->q.allFinite(), InputError,
                       "set '{}', image '{}': {} encoder values, expected {} finite ones", id_set,
                       id[k]->image, id[k]->q.size(), model.num_actuators());
    for (int i = 0; i < kLegs; ++i) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (const int rod : leg_rods[static_cast<std::size_t>(i)])
        if (const RodObservation* r = find_rod(*id[k], rod)) sum += line_of(*r, *id[k], id_set).u;
      PMCAL_THROW_UNLESS(sum.norm() > 0.5, InputError,
                         "set '{}', image '{}': leg {} is not observed (no rod line)", id_set,
                         id[k]->image, i + 1);
      u[k][static_cast<std::size_t>(i)] = sum.normalized();
      u_sum += u[k][static_cast<std::size_t>(i)];
    }
  }

  // The base axes: y along the actuators 1, 2 -> 3, 4, z_B so that the legs hang below.
  const auto& A0 = s1.A0;
  Eigen::Vector3d y_dir = (A0[2] + A0[3]) - (A0[0] + A0[1]);
  y_dir -= y_dir.dot(s1.x_B) * s1.x_B;
  PMCAL_THROW_UNLESS(y_dir.norm() > 1e-6, InputError,
                     "step 1: the two actuator lines coincide ({:.3g} m apart)", y_dir.norm() / 2);
  Eigen::Vector3d z_B = s1.x_B.cross(y_dir.normalized());
  if (z_B.dot(u_sum) > 0) z_B = -z_B;
  const Eigen::Vector3d y_B = z_B.cross(s1.x_B);
  PMCAL_THROW_UNLESS(
      y_B.dot(y_dir) > 0, InputError,
      "actuators 3 and 4 are on the -y_B side of actuators 1 and 2 (y_B = z_B x x_B, "
      "z_B pointing away from the legs): the actuator numbering or the camera "
      "frame's handedness does not match the I4 model");
  result.y_B_C = y_B;
  result.z_B_C = z_B;

  // Step 2, eq. (9)-(10).
  const Eigen::Vector3d O = A0[0];
  const Eigen::Vector4d p =
      step2({A0[1] - O, A0[2] - O, A0[3] - O}, s1.x_B, y_B, &result.dot_residual);
  const double q0[kLegs] = {0.0, p[0], p[1], p[2]};
  const double H = p[3];

  // Step 3, eq. (11): A_i(q) of the step-2 model, in C.
  const auto A_C = [&](const Sample& s, int i) -> Eigen::Vector3d {
    return O + (s.q[i] + q0[i]) * s1.x_B + (i >= 2 ? 2 * H : 0.0) * y_B;
  };
  // |B_i B_j|^2 = |a + L b|^2 = a.a + 2 L a.b + L^2 b.b, a = A_j - A_i, b = u_j - u_i.
  const auto squared_distance = [&](std::size_t k, int i, int j) -> Eigen::Vector3d {
    const Eigen::Vector3d a = A_C(*id[k], j) - A_C(*id[k], i);
    const Eigen::Vector3d b = u[k][static_cast<std::size_t>(j)] - u[k][static_cast<std::size_t>(i)];
    return {a.squaredNorm(), 2 * a.dot(b), b.squaredNorm()};
  };
  std::vector<Eigen::Vector3d> terms;
  for (std::size_t k = 0; k + 1 < id.size(); ++k) {
    terms.push_back(squared_distance(k + 1, 0, 1) - squared_distance(k, 0, 1));
    terms.push_back(squared_distance(k + 1, 2, 3) - squared_distance(k, 2, 3));
  }
  double F = 0;
  const double L = minimise_quartic(terms, &F);
  result.L_residual = std::sqrt(F / static_cast<double>(terms.size()));

  // Step 4: S and D from the platform joints B_i = A_i + L u_i.
  std::vector<double> S_k, D_k;
  for (std::size_t k = 0; k < id.size(); ++k) {
    std::array<Eigen::Vector3d, kLegs> B;
    for (int i = 0; i < kLegs; ++i)
      B[static_cast<std::size_t>(i)] = A_C(*id[k], i) + L * u[k][static_cast<std::size_t>(i)];
    S_k.push_back(((B[1] - B[0]).norm() + (B[3] - B[2]).norm()) / 4);
    D_k.push_back((y_B.dot(B[2] - B[0]) + y_B.dot(B[3] - B[1])) / 4);
  }
  const auto mean_sd = [](const std::vector<double>& v, double* sd) {
    double m = 0, s = 0;
    for (const double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (const double x : v) s += (x - m) * (x - m);
    *sd = std::sqrt(s / static_cast<double>(std::max<std::size_t>(v.size() - 1, 1)));
    return m;
  };
  const double S = mean_sd(S_k, &result.S_sd);
  const double D = mean_sd(D_k, &result.D_sd);

  result.geometry = nominal;
  result.geometry.set("H", H);
  result.geometry.set("q02", q0[1]);
  result.geometry.set("q03", q0[2]);
  result.geometry.set("q04", q0[3]);
  result.geometry.set("S", S);
  result.geometry.set("D", D);
  result.geometry.set("L", L);
  PMCAL_THROW_UNLESS(result.geometry.values().allFinite(), NumericalError,
                     "the four-step legs method gave a non-finite geometry");
  result.identification_poses = static_cast<int>(id.size());
  return result;
}

}  // namespace pmcal
