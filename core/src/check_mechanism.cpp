#include "pmcal/core/testing/check_mechanism.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "pmcal/core/error.hpp"

namespace pmcal::testing {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
// Relative step of the central differences: it balances the truncation error (h^2)
// against the rounding error of the differenced functions (~100 eps / h).
constexpr double kStep = 1e-5;
// Exact quantities computed two ways (analytic J against Jets, round trips) agree
// to rounding; this leaves room for ill-conditioned poses.
constexpr double kExact = 1e-9;

using Namer = std::function<std::string(Eigen::Index)>;
using Function = std::function<VectorXd(const VectorXd&)>;

std::string describe(const VectorXd& v, const std::vector<std::string>& names) {
  std::string out = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    out += fmt::format("{}{}={:.9g}", i ? ", " : "", names[i], v[i]);
  return out + ")";
}

/// Reduces each coordinate of a pose difference by its period (0: none).
VectorXd wrapped(VectorXd d, const VectorXd& periods) {
  for (Eigen::Index i = 0; i < d.size(); ++i)
    if (periods[i] > 0) d[i] -= periods[i] * std::round(d[i] / periods[i]);
  return d;
}

VectorXd row_major(const MatrixXd& M) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> R = M;
  return Eigen::Map<const VectorXd>(R.data(), R.size());
}

VectorXd rod_ends(const std::vector<Rod>& rods) {
  VectorXd v(6 * rods.size());
  for (std::size_t k = 0; k < rods.size(); ++k) v.segment<6>(6 * k) << rods[k].A, rods[k].B;
  return v;
}

/// Twist (p - p0, log(R R0^T)) of T relative to T0.
VectorXd twist(const Eigen::Isometry3d& T, const Eigen::Isometry3d& T0) {
  VectorXd t(6);
  const Eigen::AngleAxisd aa(T.linear() * T0.linear().transpose());
  t << T.translation() - T0.translation(), aa.angle() * aa.axis();
  return t;
}

/// T perturbed by a twist (dp, dw): p <- p + dp, R <- exp([dw]x) R.
Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T, const VectorXd& tw) {
  Eigen::Isometry3d out = T;
  out.translation() += tw.head<3>();
  const Eigen::Vector3d dw = tw.tail<3>();
  if (dw.norm() > 0) out.linear() = Eigen::AngleAxisd(dw.norm(), dw.normalized()) * T.linear();
  return out;
}

/// What every check needs: the model, the geometry, the poses, the names.
struct Context {
  const MechanismModel& model;
  const VectorXd& xi;
  const std::vector<VectorXd>& poses;
  const CheckOptions& options;
  VectorXd periods;
  std::vector<std::string> joints, params;

  std::string pose(const VectorXd& X) const { return describe(X, model.pose_names()); }
  Namer joint() const {
    return [this](Eigen::Index i) { return joints[i]; };
  }
  Namer param() const {
    return [this](Eigen::Index j) { return params[j]; };
  }
  Namer coordinate() const {
    return [this](Eigen::Index j) { return model.pose_names()[j]; };
  }
  Namer j_entry() const {
    return [this](Eigen::Index k) {
      const Eigen::Index m = model.pose_dim();
      return fmt::format("J({},{})", k / m + 1, k % m + 1);
    };
  }
};

Namer twist_entry() {
  return [](Eigen::Index k) {
    static const char* names[] = {"dp_x", "dp_y", "dp_z", "dw_x", "dw_y", "dw_z"};
    return std::string(names[k]);
  };
}
Namer rod_entry() {
  return [](Eigen::Index k) {
    return fmt::format("rod {} {}_{}", k / 6 + 1, k % 6 < 3 ? 'A' : 'B', "xyz"[k % 3]);
  };
}

/// Collects one check's comparisons and failures.
class Recorder {
 public:
  Recorder(std::string name, const CheckOptions& options) : options_(options) {
    result_.name = std::move(name);
  }
  void pose() { ++result_.poses; }
  /// One compared value; `what` says where, for the failure message.
  void compare(double error, double tolerance, const std::function<std::string()>& what) {
    tolerance *= options_.tolerance_scale;
    ++result_.compared;
    const double ratio = std::isfinite(error) ? error / tolerance : HUGE_VAL;
    if (ratio >= worst_ratio_) {
      worst_ratio_ = ratio;
      result_.worst_error = error;
      result_.worst_tolerance = tolerance;
    }
    if (!(error <= tolerance))
      fail(fmt::format("{}: error {:.3g} > tolerance {:.3g}", what(), error, tolerance));
  }
  /// Compares `got` with `truth` entry by entry; NaN in `truth` skips an entry.
  void compare(const MatrixXd& got, const MatrixXd& truth, const MatrixXd& tolerance,
               const std::string& where, const Namer& row, const Namer& col) {
    if (got.rows() != truth.rows() || got.cols() != truth.cols())
      return fail(fmt::format("{}: {} x {} values, expected {} x {}", where, got.rows(), got.cols(),
                              truth.rows(), truth.cols()));
    for (Eigen::Index i = 0; i < got.rows(); ++i)
      for (Eigen::Index j = 0; j < got.cols(); ++j) {
        if (std::isnan(truth(i, j)) || std::isnan(tolerance(i, j))) continue;
        compare(std::abs(got(i, j) - truth(i, j)), tolerance(i, j), [&] {
          const std::string entry = col ? fmt::format("d{}/d{}", row(i), col(j)) : row(i);
          return fmt::format("{}, {} = {:.9g}, expected {:.9g}", where, entry, got(i, j),
                             truth(i, j));
        });
      }
  }
  void fail(const std::string& message) {
    ++result_.failure_count;
    if (static_cast<int>(result_.failures.size()) < options_.failures_listed)
      result_.failures.push_back(result_.name + ": " + message);
  }
  /// Runs `body`; an exception from the model is this check's failure at `X`.
  template <class Body>
  void at(const Context& c, const VectorXd& X, const Body& body) {
    pose();
    try {
      body();
    } catch (const std::exception& e) {
      fail(fmt::format("at pose {}: threw: {}", c.pose(X), e.what()));
    }
  }
  void skip(int count, const std::string& why) {
    skipped_ += count;
    if (count > 0) result_.note = fmt::format("{} skipped: {}", skipped_, why);
  }
  void note(const std::string& text) { result_.note = text; }
  void not_applicable(const std::string& why) {
    result_.applicable = false;
    result_.note = why;
  }
  CheckResult result() const { return result_; }

 private:
  const CheckOptions& options_;
  CheckResult result_;
  double worst_ratio_ = -1.0;
  int skipped_ = 0;
};

/// Tolerance for an exact value computed another way: kExact, relative above 1.
MatrixXd exact_tolerance(const MatrixXd& truth) {
  return kExact * (1.0 + truth.array().abs()).matrix();
}

/// Central differences of f at x at steps h and 2h, extrapolated (Richardson), with
/// a tolerance per entry: the difference between the two steps' estimates (the
/// truncation error) plus the rounding of f, `noise` relative to its values. A step
/// that throws (it leaves the workspace) gives a NaN column. `periods` (may be
/// null) wraps f's values.
struct Differences {
  MatrixXd value, tolerance;
  int skipped = 0;
};
Differences central_differences(const Function& f, const VectorXd& x, Eigen::Index rows,
                                double noise, const VectorXd* periods = nullptr) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Differences d{MatrixXd::Constant(rows, x.size(), nan), MatrixXd::Constant(rows, x.size(), nan)};
  const auto delta = [&](const VectorXd& a, const VectorXd& b) {
    return periods ? wrapped(a - b, *periods) : VectorXd(a - b);
  };
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double h = kStep * std::max(1.0, std::abs(x[j]));
    std::array<VectorXd, 4> v;  // f at x + h, x - h, x + 2h, x - 2h
    try {
      const double steps[4] = {h, -h, 2 * h, -2 * h};
      for (int s = 0; s < 4; ++s) {
        VectorXd y = x;
        y[j] += steps[s];
        v[s] = f(y);
        if (v[s].size() != rows) throw InputError("wrong size");
      }
    } catch (const Error&) {
      ++d.skipped;
      continue;
    }
    const VectorXd d1 = delta(v[0], v[1]) / (2 * h), d2 = delta(v[2], v[3]) / (4 * h);
    const VectorXd scale = v[0].cwiseAbs().cwiseMax(v[1].cwiseAbs()).cwiseMax(v[2].cwiseAbs());
    // Richardson: d1 = f' + c h^2, d2 = f' + 4 c h^2; (4 d1 - d2) / 3 cancels c h^2,
    // and |d1 - d2| = 3 c h^2 bounds what is left with a wide margin.
    d.value.col(j) = (4 * d1 - d2) / 3;
    d.tolerance.col(j) =
        (d1 - d2).cwiseAbs() + (noise / h) * scale + 1e-10 * (1.0 + d1.array().abs()).matrix();
  }
  return d;
}

/// `exact` (rows of f x entries of x) against central differences of f at x.
void check_against_differences(Recorder& rec, const Context& c, const VectorXd& X,
                               const MatrixXd& exact, const Function& f, const VectorXd& x,
                               const Namer& row, const Namer& col, double noise = 100 * kEps,
                               const VectorXd* periods = nullptr) {
  const Differences d = central_differences(f, x, exact.rows(), noise, periods);
  rec.skip(d.skipped, "a difference step left the workspace");
  rec.compare(exact, d.value, d.tolerance, fmt::format("at pose {}", c.pose(X)), row, col);
}

CheckResult check_jacobian(const Context& c) {
  Recorder rec("jacobian = IKM's automatic dq/dX", c.options);
  for (const VectorXd& X : c.poses)
    rec.at(c, X, [&] {
      MatrixXd dq_dX;
      c.model.ikm(c.xi, X, nullptr, &dq_dX);
      const MatrixXd J = c.model.jacobian(c.xi, X);
      const Namer entry = [&](Eigen::Index k) { return c.j_entry()(k); };
      rec.compare(
          row_major(J), row_major(dq_dX), exact_tolerance(row_major(dq_dX)),
          fmt::format("at pose {}", c.pose(X)),
          [&](Eigen::Index k) {
            const Eigen::Index m = c.model.pose_dim();
            return fmt::format("{} = d{}/d{}", entry(k), c.joints[k / m],
                               c.model.pose_names()[k % m]);
          },
          nullptr);
    });
  return rec.result();
}

CheckResult check_dkm_of_ikm(const Context& c) {
  Recorder rec("dkm(ikm(X)) = X", c.options);
  const PoseBox box = c.model.workspace_box();
  int other_assembly = 0;
  for (const VectorXd& X : c.poses)
    rec.at(c, X, [&] {
      const VectorXd q = c.model.ikm(c.xi, X);
      VectorXd back = c.model.dkm(c.xi, q);
      // The DKM from the workspace centre may find another assembly of the same q:
      // not a kernel error; check it from a seed near X instead.
      const bool same = wrapped(back - X, c.periods).lpNorm<Eigen::Infinity>() <
                        kExact * (1 + X.lpNorm<Eigen::Infinity>());
      if (!same && (c.model.ikm(c.xi, back) - q).lpNorm<Eigen::Infinity>() < kExact) {
        ++other_assembly;
        const VectorXd seed = X + 1e-3 * (box.upper - box.lower);
        back = c.model.dkm(c.xi, q, &seed);
      }
      rec.compare(wrapped(back - X, c.periods) + X, X, exact_tolerance(X),
                  fmt::format("at pose {}", c.pose(X)), c.coordinate(), nullptr);
    });
  if (other_assembly)
    rec.note(
        fmt::format("{} poses: from the workspace centre the DKM found another assembly; "
                    "checked from a seed near X",
                    other_assembly));
  return rec.result();
}

CheckResult check_ikm_of_dkm(const Context& c) {
  Recorder rec("ikm(dkm(q)) = q", c.options);
  std::mt19937_64 rng(c.options.seed + 1);
  std::normal_distribution<double> small(0.0, 1e-3);
  const PoseBox stroke = c.model.joint_limits();
  int skipped = 0;
  for (const VectorXd& X : c.poses)
    rec.at(c, X, [&] {
      // A joint vector no IKM produced: q moved by about 1e-3 (in joint units).
      VectorXd q = c.model.ikm(c.xi, X);
      for (Eigen::Index i = 0; i < q.size(); ++i) q[i] += small(rng);
      if ((q.array() < stroke.lower.array()).any() || (q.array() > stroke.upper.array()).any())
        return void(++skipped);
      VectorXd X2;
      try {
        X2 = c.model.dkm(c.xi, q, &X);
      } catch (const WorkspaceError&) {
        return void(++skipped);
      }
      rec.compare(c.model.ikm(c.xi, X2), q, exact_tolerance(q),
                  fmt::format("at joints {} near pose {}", describe(q, c.joints), c.pose(X)),
                  c.joint(), nullptr);
    });
  rec.skip(skipped, "the moved joint vector left the stroke or has no assembly");
  return rec.result();
}

std::vector<CheckResult> check_parameter_derivatives(const Context& c) {
  Recorder ikm_xi("ikm: dq/dxi", c.options), J_xi("jacobian: dJ/dxi", c.options),
      J_X("jacobian: dJ/dX", c.options), dkm_xi("dkm: dX/dxi", c.options);
  const auto& m = c.model;
  for (const VectorXd& X : c.poses) {
    ikm_xi.at(c, X, [&] {
      MatrixXd dq_dxi;
      m.ikm(c.xi, X, &dq_dxi);
      check_against_differences(
          ikm_xi, c, X, dq_dxi, [&](const VectorXd& p) { return m.ikm(p, X); }, c.xi, c.joint(),
          c.param());
    });
    MatrixXd dJ_dxi, dJ_dX;
    J_xi.at(c, X, [&] {
      m.jacobian(c.xi, X, &dJ_dxi, &dJ_dX);
      check_against_differences(
          J_xi, c, X, dJ_dxi, [&](const VectorXd& p) { return row_major(m.jacobian(p, X)); }, c.xi,
          c.j_entry(), c.param());
    });
    J_X.at(c, X, [&] {
      m.jacobian(c.xi, X, &dJ_dxi, &dJ_dX);
      check_against_differences(
          J_X, c, X, dJ_dX, [&](const VectorXd& x) { return row_major(m.jacobian(c.xi, x)); }, X,
          c.j_entry(), c.coordinate());
    });
    dkm_xi.at(c, X, [&] {
      const VectorXd q = m.ikm(c.xi, X);
      MatrixXd dX_dxi;
      m.dkm(c.xi, q, &X, &dX_dxi);
      // The DKM's Newton stops at a joint residual of ~1e-13: its rounding is larger.
      check_against_differences(
          dkm_xi, c, X, dX_dxi, [&](const VectorXd& p) { return m.dkm(p, q, &X); }, c.xi,
          c.coordinate(), c.param(), 1e-11, &c.periods);
    });
  }
  return {ikm_xi.result(), J_xi.result(), J_X.result(), dkm_xi.result()};
}

std::vector<CheckResult> check_leg_derivatives(const Context& c) {
  Recorder by_xi("legs: d(A,B)/dxi", c.options), by_X("legs: d(A,B)/dX", c.options);
  const auto& m = c.model;
  for (const VectorXd& X : c.poses) {
    std::vector<RodJacobians> d;
    const auto stacked = [&](bool of_xi) {
      MatrixXd S(6 * d.size(), of_xi ? c.xi.size() : X.size());
      for (std::size_t k = 0; k < d.size(); ++k)
        S.middleRows(6 * k, 6) = of_xi ? d[k].dAB_dxi : d[k].dAB_dX;
      return S;
    };
    by_xi.at(c, X, [&] {
      m.legs(c.xi, X, &d);
      check_against_differences(
          by_xi, c, X, stacked(true), [&](const VectorXd& p) { return rod_ends(m.legs(p, X)); },
          c.xi, rod_entry(), c.param());
    });
    by_X.at(c, X, [&] {
      m.legs(c.xi, X, &d);
      check_against_differences(
          by_X, c, X, stacked(false), [&](const VectorXd& x) { return rod_ends(m.legs(c.xi, x)); },
          X, rod_entry(), c.coordinate());
    });
  }
  return {by_xi.result(), by_X.result()};
}

std::vector<CheckResult> check_end_effector(const Context& c) {
  Recorder by_X("end_effector: dtwist/dX", c.options), by_xi("end_effector: dtwist/dxi", c.options);
  const auto& m = c.model;
  for (const VectorXd& X : c.poses) {
    MatrixXd dX, dxi;
    Eigen::Isometry3d X_BE;
    by_X.at(c, X, [&] {
      X_BE = m.end_effector(c.xi, X, &dX, &dxi);
      check_against_differences(
          by_X, c, X, dX, [&](const VectorXd& x) { return twist(m.end_effector(c.xi, x), X_BE); },
          X, twist_entry(), c.coordinate());
    });
    by_xi.at(c, X, [&] {
      X_BE = m.end_effector(c.xi, X, &dX, &dxi);
      check_against_differences(
          by_xi, c, X, dxi, [&](const VectorXd& p) { return twist(m.end_effector(p, X), X_BE); },
          c.xi, twist_entry(), c.param());
    });
  }
  return {by_X.result(), by_xi.result()};
}

std::vector<CheckResult> check_pose_from_end_effector(const Context& c) {
  Recorder inv("pose_from_end_effector(end_effector(X)) = X", c.options),
      by_tw("pose_from_end_effector: dX/dtwist", c.options),
      by_xi("pose_from_end_effector: dX/dxi", c.options);
  const auto& m = c.model;
  try {
    m.pose_from_end_effector(c.xi, m.end_effector(c.xi, c.poses.front()));
  } catch (const InputError& e) {
    for (Recorder* r : {&inv, &by_tw, &by_xi}) r->not_applicable(e.what());
    return {inv.result(), by_tw.result(), by_xi.result()};
  } catch (const std::exception&) {  // reported below, pose by pose
  }
  for (const VectorXd& X : c.poses) {
    std::optional<Eigen::Isometry3d> X_BE;  // empty when end_effector failed at X
    MatrixXd d_tw, d_xi;
    inv.at(c, X, [&] {
      X_BE = m.end_effector(c.xi, X);
      const VectorXd back = m.pose_from_end_effector(c.xi, *X_BE, &d_tw, &d_xi);
      inv.compare(wrapped(back - X, c.periods) + X, X, exact_tolerance(X),
                  fmt::format("at pose {}", c.pose(X)), c.coordinate(), nullptr);
    });
    if (!X_BE) continue;  // inv reported why
    by_tw.at(c, X, [&] {
      m.pose_from_end_effector(c.xi, *X_BE, &d_tw, &d_xi);
      check_against_differences(
          by_tw, c, X, d_tw,
          [&](const VectorXd& t) { return m.pose_from_end_effector(c.xi, perturbed(*X_BE, t)); },
          VectorXd::Zero(6), c.coordinate(), twist_entry(), 100 * kEps, &c.periods);
    });
    by_xi.at(c, X, [&] {
      m.pose_from_end_effector(c.xi, *X_BE, &d_tw, &d_xi);
      check_against_differences(
          by_xi, c, X, d_xi, [&](const VectorXd& p) { return m.pose_from_end_effector(p, *X_BE); },
          c.xi, c.coordinate(), c.param(), 100 * kEps, &c.periods);
    });
  }
  return {inv.result(), by_tw.result(), by_xi.result()};
}

/// The frame that carries rod `rod`'s end B: the platform part of its leg in the
/// URDF description where the mechanism gives one, otherwise E.
Eigen::Isometry3d platform_frame(const Context& c, const VectorXd& X, const Rod& rod) {
  const Eigen::Isometry3d X_BE = c.model.end_effector(c.xi, X);
  if (!c.model.describes_urdf()) return X_BE;
  const UrdfGeometry urdf = c.model.urdf_geometry(c.xi, X);
  PMCAL_THROW_UNLESS(rod.leg >= 0 && rod.leg < static_cast<int>(urdf.legs.size()), InputError,
                     "a rod's leg {} has no leg in the URDF description", rod.leg + 1);
  const int part = urdf.legs[rod.leg].part;
  PMCAL_THROW_UNLESS(part >= 0 && part < static_cast<int>(urdf.X_EP.size()), InputError,
                     "leg {} ends on platform part {}, which the URDF description lacks",
                     rod.leg + 1, part);
  return X_BE * urdf.X_EP[part];
}

/// Range (max - min) of a series.
double range(const std::vector<double>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

/// The rods against the IKM: B fixed on its platform frame across poses, A moved by
/// its own leg's actuator only (dA/dX along dq_leg/dX), lengths constant or
/// following the actuator, positive and finite.
std::vector<CheckResult> check_rods(const Context& c) {
  Recorder fixed_B("legs: B fixed on the platform", c.options),
      moved_A("legs: A moved by its own actuator only", c.options),
      lengths("legs: rod lengths constant or following the actuator", c.options);
  const auto& m = c.model;
  fixed_B.note(m.describes_urdf() ? "B in its leg's platform part (URDF description)"
                                  : "B in the end-effector frame E");
  std::vector<Eigen::Vector3d> p_FB0;            // B in its frame at the first pose
  std::vector<std::vector<double>> L, Lmq, Lpq;  // per rod: |AB|, |AB| - q, |AB| + q
  VectorXd X0;
  for (const VectorXd& X : c.poses) {
    std::vector<Rod> rods;
    VectorXd q;
    MatrixXd dq_dX;
    std::vector<RodJacobians> d;
    fixed_B.at(c, X, [&] {
      q = m.ikm(c.xi, X, nullptr, &dq_dX);
      rods = m.legs(c.xi, X, &d);
      if (p_FB0.empty()) {
        std::vector<Eigen::Vector3d> first;
        for (const Rod& rod : rods) first.push_back(platform_frame(c, X, rod).inverse() * rod.B);
        X0 = X;
        p_FB0 = first;
        L.resize(rods.size()), Lmq.resize(rods.size()), Lpq.resize(rods.size());
      }
      PMCAL_THROW_UNLESS(rods.size() == p_FB0.size(), NumericalError,
                         "{} rods here, {} at the first pose", rods.size(), p_FB0.size());
      for (std::size_t k = 0; k < rods.size(); ++k) {
        const Eigen::Vector3d p_FB = platform_frame(c, X, rods[k]).inverse() * rods[k].B;
        fixed_B.compare((p_FB - p_FB0[k]).norm(), kExact * (1 + p_FB0[k].norm()), [&] {
          return fmt::format("rod {} (leg {}): B moves on its frame between pose {} and pose {}",
                             k + 1, rods[k].leg + 1, c.pose(X0), c.pose(X));
        });
      }
    });
    if (rods.size() != L.size() || q.size() != m.num_actuators()) continue;  // failed above
    moved_A.at(c, X, [&] {
      for (std::size_t k = 0; k < rods.size(); ++k) {
        const int leg = rods[k].leg;
        PMCAL_THROW_UNLESS(leg >= 0 && leg < m.num_actuators(), InputError,
                           "rod {} names leg {}, the mechanism has {}", k + 1, leg + 1,
                           m.num_actuators());
        // dA/dX = a g with g = dq_leg/dX: the part of dA/dX off g must vanish.
        const Eigen::RowVectorXd g = dq_dX.row(leg);
        const MatrixXd dA = d[k].dAB_dX.topRows(3);
        const MatrixXd off =
            g.squaredNorm() > 0 ? MatrixXd(dA - dA * g.transpose() * g / g.squaredNorm()) : dA;
        Eigen::Index axis, col;
        const double error = off.cwiseAbs().maxCoeff(&axis, &col);
        moved_A.compare(error, kExact * (1 + dA.cwiseAbs().maxCoeff()), [&] {
          const Eigen::RowVectorXd row = dA.row(axis);
          return fmt::format(
              "rod {} (leg {}) at pose {}: A moves with the pose other than through "
              "q{}: dA_{}/dX = ({:.6g}) is no multiple of dq{}/dX = ({:.6g})",
              k + 1, leg + 1, c.pose(X), leg + 1, "xyz"[axis],
              fmt::join(row.begin(), row.end(), ", "), leg + 1,
              fmt::join(g.begin(), g.end(), ", "));
        });
      }
    });
    lengths.at(c, X, [&] {
      for (std::size_t k = 0; k < rods.size(); ++k) {
        const double len = (rods[k].B - rods[k].A).norm();
        if (!(std::isfinite(len) && len > 0) ||
            !(std::isfinite(rods[k].radius) && rods[k].radius >= 0))
          lengths.fail(
              fmt::format("rod {} at pose {}: length {} and radius {}: not positive "
                          "and finite",
                          k + 1, c.pose(X), len, rods[k].radius));
        L[k].push_back(len);
        const int leg = rods[k].leg;
        if (leg < 0 || leg >= q.size()) continue;  // moved_A reports it
        Lmq[k].push_back(len - q[leg]);
        Lpq[k].push_back(len + q[leg]);
      }
    });
  }
  for (std::size_t k = 0; k < L.size(); ++k) {
    if (L[k].empty()) continue;
    const double best = std::min({range(L[k]), range(Lmq[k]), range(Lpq[k])});
    const double top = *std::max_element(L[k].begin(), L[k].end());
    lengths.compare(best, kExact * (1 + top), [&] {
      return fmt::format(
          "rod {}: |AB| varies by {:.6g} over the poses, |AB| - q by {:.6g}, "
          "|AB| + q by {:.6g}: neither constant nor following its actuator",
          k + 1, range(L[k]), range(Lmq[k]), range(Lpq[k]));
    });
  }
  return {fixed_B.result(), moved_A.result(), lengths.result()};
}

CheckResult check_jacobian_from_directions(const Context& c) {
  Recorder rec("jacobian_from_directions = jacobian", c.options);
  const auto& m = c.model;
  if (!m.has_jacobian_from_directions()) {
    rec.not_applicable("the mechanism does not declare it");
    return rec.result();
  }
  for (const VectorXd& X : c.poses)
    rec.at(c, X, [&] {
      // Each leg's direction A -> B, from its first rod (a parallelogram's are parallel).
      std::vector<Eigen::Vector3d> u(m.num_actuators(), Eigen::Vector3d::Zero());
      for (const Rod& rod : m.legs(c.xi, X))
        if (u.at(rod.leg).isZero()) u[rod.leg] = (rod.B - rod.A).normalized();
      const MatrixXd J = m.jacobian(c.xi, X);
      const MatrixXd Ju = m.jacobian_from_directions(c.xi, u);
      // NaN in Ju: an entry the directions do not determine, skipped.
      const VectorXd got = row_major(Ju), truth = row_major(J);
      VectorXd masked = truth;
      for (Eigen::Index k = 0; k < got.size(); ++k)
        if (std::isnan(got[k])) masked[k] = std::numeric_limits<double>::quiet_NaN();
      rec.compare(got, masked, exact_tolerance(truth), fmt::format("at pose {}", c.pose(X)),
                  c.j_entry(), nullptr);
    });
  return rec.result();
}

/// geometry_from_urdf(urdf_geometry(xi, X)) = xi, at xi and at a geometry whose every
/// parameter is moved by a different amount (so that two parameters read from each
/// other's place do not pass by being equal).
CheckResult check_urdf(const Context& c) {
  Recorder rec("geometry_from_urdf(urdf_geometry(xi)) = xi", c.options);
  const auto& m = c.model;
  if (!m.describes_urdf()) {
    rec.not_applicable("the mechanism does not describe its URDF");
    return rec.result();
  }
  VectorXd moved = c.xi;
  for (Eigen::Index j = 0; j < moved.size(); ++j)
    moved[j] +=
        1e-3 * (1.0 + static_cast<double>(j) / moved.size()) * std::max(1.0, std::abs(moved[j]));
  for (const VectorXd& X : c.poses)
    for (const VectorXd* xi : std::array<const VectorXd*, 2>{&c.xi, &moved})
      rec.at(c, X, [&] {
        const VectorXd back = m.geometry_from_urdf(m.urdf_geometry(*xi, X));
        rec.compare(back, *xi, kExact * 1e-3 * (1.0 + xi->array().abs()).matrix(),
                    fmt::format("{}at pose {}", xi == &moved ? "moved geometry, " : "", c.pose(X)),
                    c.param(), nullptr);
      });
  return rec.result();
}

}  // namespace

bool MechanismCheckReport::passed() const {
  return std::all_of(checks.begin(), checks.end(), [](const CheckResult& r) { return r.passed(); });
}

std::string MechanismCheckReport::summary() const {
  std::string out;
  for (const CheckResult& r : checks) {
    const char* status = !r.applicable ? "n/a " : r.passed() ? "ok  " : "FAIL";
    out += fmt::format("{} {:<56}", status, r.name);
    if (r.applicable && r.compared > 0)
      out += fmt::format(" worst {:9.2e} (tolerance {:8.2e})", r.worst_error, r.worst_tolerance);
    if (r.failure_count) out += fmt::format(", {} failures", r.failure_count);
    if (!r.note.empty()) out += fmt::format("  [{}]", r.note);
    out += '\n';
  }
  return out;
}

MechanismCheckReport check_mechanism(const MechanismModel& model, const VectorXd& xi,
                                     const CheckOptions& options) {
  PMCAL_THROW_UNLESS(
      xi.size() == static_cast<Eigen::Index>(model.parameter_info().size()) && xi.allFinite(),
      InputError, "geometry for '{}' has {} values (expected {}) or is not finite", model.name(),
      xi.size(), model.parameter_info().size());
  MechanismCheckReport report;
  report.mechanism = model.name();
  Recorder sampling("sample_workspace: reachable poses", options);
  try {
    std::mt19937_64 rng(options.seed);
    ParameterSet geometry = model.nominal();  // the kernel's default strokes
    geometry.values() = xi;
    report.poses = sample_workspace(model, geometry, options.poses, rng);
  } catch (const std::exception& e) {
    sampling.fail(e.what());
  }
  report.checks.push_back(sampling.result());
  if (report.poses.empty()) return report;

  Context c{model, xi, report.poses, options, VectorXd::Zero(model.pose_dim()), {}, {}};
  for (int i = 1; i <= model.num_actuators(); ++i) c.joints.push_back(fmt::format("q{}", i));
  for (const ParameterInfo& p : model.parameter_info()) c.params.push_back(p.name);
  try {
    c.periods = model.pose_periods(xi);
  } catch (const std::exception& e) {
    sampling.fail(fmt::format("pose_periods threw: {}", e.what()));
    report.checks.back() = sampling.result();
  }
  const auto add = [&](std::vector<CheckResult> results) {
    for (CheckResult& r : results) report.checks.push_back(std::move(r));
  };
  report.checks.push_back(check_jacobian(c));
  report.checks.push_back(check_dkm_of_ikm(c));
  report.checks.push_back(check_ikm_of_dkm(c));
  add(check_parameter_derivatives(c));
  add(check_leg_derivatives(c));
  add(check_end_effector(c));
  add(check_pose_from_end_effector(c));
  add(check_rods(c));
  report.checks.push_back(check_jacobian_from_directions(c));
  report.checks.push_back(check_urdf(c));
  return report;
}

}  // namespace pmcal::testing
