#include "legs_four_step.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>

#include "fixed_point.hpp"
#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

constexpr int kLegs = 4;
/// Encoder values closer than this (m) are the same locked value.
constexpr double kLockTolerance = 1e-6;
/// Lines whose directions span less than this (rad, roughly) do not determine a point.
constexpr double kMinLineSpread = 1e-4;

/// The rod's unit direction (steps 3 and 4 need no more).
Eigen::Vector3d direction_of(const RodObservation& rod, const Sample& sample, std::string_view set) {
  const double n = rod.u_C.norm();
  PMCAL_THROW_UNLESS(std::isfinite(n) && n > 0.5 && (!rod.m_C || rod.m_C->allFinite()), InputError,
                     "set '{}', image '{}': rod {} has a non-finite or non-unit direction", set,
                     sample.image, rod.rod);
  return rod.u_C / n;
}

/// The rod's line, its point nearest C and their covariance.
legs4::MeasuredLine line_of(const RodObservation& rod, const Sample& sample, std::string_view set) {
  assert(rod.m_C.has_value());
  legs4::MeasuredLine l;
  l.u = direction_of(rod, sample, set);
  l.p = l.u.cross(*rod.m_C);
  l.cov = rod_direction_point_covariance(rod);
  return l;
}

/// Throws unless the lines' directions spread enough to determine the point they pivot
/// about: the smallest eigenvalue of sum (I - u u^T) / n.
void check_spread(const std::vector<legs4::MeasuredLine>& lines, const std::string& what) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (const legs4::MeasuredLine& l : lines) M += Eigen::Matrix3d::Identity() - l.u * l.u.transpose();
  const double n = static_cast<double>(lines.size());
  const double lambda = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M).eigenvalues()[0] / n;
  PMCAL_THROW_UNLESS(lambda > kMinLineSpread * kMinLineSpread, InputError,
                     "{}: the {} rod lines are (nearly) parallel (smallest eigenvalue of "
                     "sum(I - u u^T) / n = {:.3g}) and do not determine the joint: move the "
                     "end-effector more while the actuator is locked",
                     what, lines.size(), lambda);
}

/// Rods of each leg, from the model at the workspace centre, and each rod's joint offset
/// along x_B from its leg's A_i (+-rod_spacing / 2 on the I4).
struct LegRods {
  std::array<std::vector<int>, kLegs> rods;
  std::vector<double> offset;  ///< per rod, m
};

LegRods rods_per_leg(const MechanismModel& model, const ParameterSet& nominal) {
  const PoseBox box = model.workspace_box();
  const Eigen::VectorXd X = (box.lower + box.upper) / 2;
  LegRods out;
  const std::vector<Rod> rods = model.legs(nominal.values(), X);
  std::array<Eigen::Vector3d, kLegs> mid;
  mid.fill(Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < rods.size(); ++k) {
    assert(rods[k].leg >= 0 && rods[k].leg < kLegs);
    out.rods[static_cast<std::size_t>(rods[k].leg)].push_back(static_cast<int>(k));
    mid[static_cast<std::size_t>(rods[k].leg)] += rods[k].A;
  }
  for (std::size_t k = 0; k < rods.size(); ++k) {
    const auto leg = static_cast<std::size_t>(rods[k].leg);
    out.offset.push_back(
        (rods[k].A - mid[leg] / static_cast<double>(out.rods[leg].size())).dot(Eigen::Vector3d::UnitX()));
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

/// Step 1: the joints of every locked rod and the actuator axis in one weighted least
/// squares of all the locked sets' lines (fixed_point.hpp): rod r's joint at J_r + q x_B.
Step1 step1(const MechanismModel& model, const std::vector<Sample>& samples,
            const LegRods& legs) {
  Step1 out;
  const auto& leg_rods = legs.rods;
  std::vector<legs4::PivotLine> pivots;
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
    for (const auto& group : groups) {
      double q_mean = 0;
      for (const Sample* s : group) q_mean += s->q[i];
      q_mean /= static_cast<double>(group.size());
      PMCAL_THROW_UNLESS(
          group.size() >= 2, InputError,
          "set '{}': actuator {} locked at q_{} = {:.6f} m has {} pose (image '{}'); "
          "each locked value needs at least 2 poses to intersect the rod lines",
          set, i + 1, i + 1, q_mean, group.size(), group.front()->image);
      // The leg's rods pivot about A_i(q) + o_r x_B: one joint per leg.
      std::vector<legs4::MeasuredLine> lines;
      int directions_only = 0;
      for (const int rod : leg_rods[static_cast<std::size_t>(i)])
        for (const Sample* s : group)
          if (const RodObservation* r = find_rod(*s, rod)) {
            if (!r->m_C) {
              ++directions_only;
              continue;
            }
            lines.push_back(line_of(*r, *s, set));
            pivots.push_back({i, s->q[i] + legs.offset[static_cast<std::size_t>(rod)], lines.back()});
          }
      const std::string what = fmt::format("set '{}', q_{} = {:.6f} m", set, i + 1, q_mean);
      PMCAL_THROW_UNLESS(lines.size() >= 2, InputError,
                         "{}: the line positions (moments m_C) of leg {}'s rods are measured {} "
                         "time(s) in {} pose(s) ({} with the direction only); at least 2 are needed",
                         what, i + 1, lines.size(), group.size(), directions_only);
      check_spread(lines, what);
      qs.push_back(q_mean);
    }
    out.q.push_back(qs);
  }
  // The free slope first (its length checks the labels), then the joints with it unit.
  const double slope = legs4::fit_pivots(pivots, kLegs, true, false).d.norm();
  PMCAL_THROW_UNLESS(slope > 0.5 && slope < 2.0, InputError,
                     "step 1: the joint centres move {:.4g} m per metre of encoder travel; "
                     "expected about 1 (are the locked sets labelled with the right actuator?)",
                     slope);
  const legs4::PivotFit fit = legs4::fit_pivots(pivots, kLegs, true, true);
  out.x_B = fit.d;
  for (int i = 0; i < kLegs; ++i) {
    const Eigen::Vector3d A0 = fit.J[static_cast<std::size_t>(i)];
    out.A0.push_back(A0);
    std::vector<Eigen::Vector3d> As;
    for (const double q : out.q[static_cast<std::size_t>(i)]) As.push_back(A0 + q * out.x_B);
    out.A.push_back(As);
  }
  out.joint_rms = fit.rms_distance;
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

/// Step 3, eq. (11): |B_i B_j| = |a + L b| (a = A_j - A_i, b = u_j - u_i per pose and pair)
/// is the same 2 S at every pose. (L, S) by Gauss-Newton on the residuals |a + L b| - 2 S,
/// from the nominal (L0, S0): F'_2 of the consecutive poses' squared distances has a second
/// minimum, which noise makes the lower one (L 120 mm long, S 66 mm short at the default
/// noise). Returns L; `S` and `rms` (m) at the solution.
double fit_L(const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& ab, double L0,
             double S0, double* S, double* rms) {
  Eigen::Vector2d x(L0, S0);
  const auto residuals = [&](const Eigen::Vector2d& y, Eigen::MatrixX2d* J) {
    Eigen::VectorXd r(static_cast<Eigen::Index>(ab.size()));
    if (J) J->resize(r.size(), 2);
    for (std::size_t k = 0; k < ab.size(); ++k) {
      const Eigen::Vector3d d = ab[k].first + y[0] * ab[k].second;
      const double n = d.norm();
      r[static_cast<Eigen::Index>(k)] = n - 2 * y[1];
      if (J) J->row(static_cast<Eigen::Index>(k)) << d.dot(ab[k].second) / n, -2.0;
    }
    return r;
  };
  for (int it = 0; it < 50; ++it) {
    Eigen::MatrixX2d J;
    const Eigen::VectorXd r = residuals(x, &J);
    const Eigen::Vector2d step = (J.transpose() * J).ldlt().solve(-J.transpose() * r);
    PMCAL_THROW_UNLESS(step.allFinite(), NumericalError,
                       "step 3 (eq. 11): the Gauss-Newton step for L is not finite: the leg "
                       "directions do not change between the identification poses?");
    x += step;
    if (step.norm() < 1e-14 * (1 + x.norm())) break;
  }
  const Eigen::VectorXd r = residuals(x, nullptr);
  PMCAL_THROW_UNLESS(r.allFinite() && x[0] > 0 && x[1] > 0, NumericalError,
                     "step 3 (eq. 11): no solution with L > 0 and S > 0 (L = {:.4g} m, S = "
                     "{:.4g} m)",
                     x[0], x[1]);
  *S = x[1];
  *rms = std::sqrt(r.squaredNorm() / static_cast<double>(r.size()));
  return x[0];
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
  const LegRods legs = rods_per_leg(model, nominal);
  const auto& leg_rods = legs.rods;

  FourStepResult result;
  // Step 1: joint centres and the actuator axis.
  const Step1 s1 = step1(model, samples, legs);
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
        if (const RodObservation* r = find_rod(*id[k], rod)) sum += direction_of(*r, *id[k], id_set);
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
  // |B_i B_j| = |a + L b|, a = A_j - A_i, b = u_j - u_i, for the pairs (1, 2) and (3, 4).
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> ab;
  for (std::size_t k = 0; k < id.size(); ++k)
    for (const auto& [i, j] : {std::pair{0, 1}, std::pair{2, 3}})
      ab.emplace_back(A_C(*id[k], j) - A_C(*id[k], i),
                      u[k][static_cast<std::size_t>(j)] - u[k][static_cast<std::size_t>(i)]);
  double S_fit = 0;  // equal to step 4's S: both are the mean distance / 2
  const double L =
      fit_L(ab, nominal.value("L"), nominal.value("S"), &S_fit, &result.L_residual);
  (void)S_fit;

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
