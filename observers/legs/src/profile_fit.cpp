#include "pmcal/observers/legs/profile_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "pmcal/observers/legs/profile_model.hpp"

namespace pmcal::legs {

namespace {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Vec7 = Eigen::Matrix<double, 7, 1>;
using Mat7 = Eigen::Matrix<double, 7, 7>;
using Mat75 = Eigen::Matrix<double, 7, 5>;

/// Pixels grouped by chunk, all of them or every 4th, with the sums of the basis terms
/// that do not move with the fit (1, s, a).
struct PixelSet {
  std::vector<FitPixel> px;
  std::vector<int> begin;  ///< of each chunk in px, and the end
  std::vector<Eigen::Matrix3d> A0;
  std::vector<Eigen::Vector3d> b0;
  std::vector<ProfileBasis> basis;  ///< of the last evaluation
};

/// Per-pixel storage, kept from one call to the next (a thread's).
struct Workspace {
  PixelSet coarse, full;
  std::vector<int> order, from_coarse;
  std::vector<double> residual, moved, coarse_residual;
  std::vector<Vec5> jacobian, coarse_jacobian;
  std::vector<Mat75> K;
  std::vector<int> todo;
  BasisScratch scratch;
};

template <typename V>
void at_least(V& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// The normal equations at one point of the geometric parameters.
struct State {
  Vec5 g;  ///< offset_1, angle_1, offset_2, angle_2 (normalised, rad), sigma (px)
  double cost = 0.0;
  Mat5 S;  ///< Schur complement of the geometric block
  Vec5 rhs;
  bool ok = false;
  bool complete = false;  ///< every pixel evaluated
};

/// The fit's problem: the pixels, the first lines, and the last evaluations.
class Problem {
 public:
  Problem(Workspace& ws, const std::vector<StripPixel>& pixels, int chunks, const LineFit& l1,
          const LineFit& l2, double f);
  Eigen::Vector2d n_of(int j, double angle) const {
    return Eigen::Rotation2Dd(angle) * lines_[j]->n;
  }
  /// On `full` (residuals into res_full, the Jacobian and K kept) or on `coarse`.
  State evaluate(PixelSet& set, const Vec5& g, double* res_full);
  /// Cost and residuals (into ws.moved) of the step from `at`, linearised; false when the
  /// model does not hold at its end.
  bool linearised(const State& at, const Vec5& step, double& cost);

  Workspace& ws;
  const std::vector<StripPixel>& pixels;
  const int chunks;
  const LineFit* lines_[2];
  const double f;
  double* residual = nullptr;  ///< of the last evaluation on all pixels, `full` order

 private:
  void make_set(PixelSet& set, int stride);
  bool evaluate_chunk(PixelSet& set, int k, bool reuse, const Limbs& limbs, const Blur& blur,
                      double* res, Vec5* jac, double S[5][5], double rhs[5], double& cost);
  bool coarse_done_ = false;  // coarse.basis holds all of coarse_g_'s
  Vec5 coarse_g_;
};

Problem::Problem(Workspace& w, const std::vector<StripPixel>& px, int n_chunks, const LineFit& l1,
                 const LineFit& l2, double px_per_unit)
    : ws(w), pixels(px), chunks(n_chunks), lines_{&l1, &l2}, f(px_per_unit) {
  std::vector<int>& order = ws.order;
  order.resize(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) order[i] = static_cast<int>(i);
  const auto by_chunk = [&](int i, int j) { return pixels[i].chunk < pixels[j].chunk; };
  if (!std::is_sorted(order.begin(), order.end(), by_chunk))
    std::stable_sort(order.begin(), order.end(), by_chunk);
  make_set(ws.coarse, 4);
  make_set(ws.full, 1);
  const std::size_t n = ws.full.px.size();
  // The full set's evaluation takes the coarse one's pixels from its last evaluation
  // when at the same point.
  ws.from_coarse.assign(n, -1);
  std::vector<int>& where = ws.order;  // no longer needed as the order
  for (std::size_t i = 0; i < n; ++i) where[ws.full.px[i].index] = static_cast<int>(i);
  for (std::size_t i = 0; i < ws.coarse.px.size(); ++i)
    ws.from_coarse[where[ws.coarse.px[i].index]] = static_cast<int>(i);
  at_least(ws.residual, n);
  at_least(ws.moved, n);
  at_least(ws.jacobian, n);
  at_least(ws.coarse_residual, ws.coarse.px.size());
  at_least(ws.coarse_jacobian, ws.coarse.px.size());
  at_least(ws.K, static_cast<std::size_t>(chunks));
  residual = ws.residual.data();
}

void Problem::make_set(PixelSet& set, int stride) {
  const LineFit &l1 = *lines_[0], &l2 = *lines_[1];
  set.px.clear();
  set.begin.assign(static_cast<std::size_t>(chunks) + 1, 0);
  set.A0.resize(static_cast<std::size_t>(chunks));
  set.b0.resize(static_cast<std::size_t>(chunks));
  for (const int i : ws.order) {
    if (i % stride != 0) continue;
    const StripPixel& p = pixels[static_cast<std::size_t>(i)];
    set.px.push_back({p.x.x() - l1.centre.x(), p.x.y() - l1.centre.y(), p.x.x() - l2.centre.x(),
                      p.x.y() - l2.centre.y(), p.s, p.a, p.grey, i});
    ++set.begin[static_cast<std::size_t>(p.chunk) + 1];
  }
  for (int k = 0; k < chunks; ++k) {
    set.begin[k + 1] += set.begin[k];
    double s = 0, a = 0, ss = 0, sa = 0, aa = 0, g = 0, gs = 0, ga = 0;
    for (int i = set.begin[k]; i < set.begin[k + 1]; ++i) {
      const FitPixel& p = set.px[i];
      s += p.s;
      a += p.a;
      ss += p.s * p.s;
      sa += p.s * p.a;
      aa += p.a * p.a;
      g += p.grey;
      gs += p.grey * p.s;
      ga += p.grey * p.a;
    }
    set.A0[k] << set.begin[k + 1] - set.begin[k], s, a, s, ss, sa, a, sa, aa;
    set.b0[k] << g, gs, ga;
  }
  at_least(set.basis, set.px.size());
}

bool Problem::evaluate_chunk(PixelSet& set, int k, bool reuse, const Limbs& limbs,
                             const Blur& blur, double* res, Vec5* jac, double S[5][5],
                             double rhs[5], double& cost) {
  Mat75* K = ws.K.data();
  const int first = set.begin[k], end = set.begin[k + 1];
  if (first == end) {
    K[k].setZero();
    return true;
  }
  // The linear photometric parameters: A_ll c = b_l, the fixed terms' part known.
  std::vector<int>& todo = ws.todo;
  todo.clear();
  for (int i = first; i < end; ++i) {
    if (reuse && ws.from_coarse[i] >= 0)
      set.basis[i] = ws.coarse.basis[ws.from_coarse[i]];
    else
      todo.push_back(i);
  }
  if (!profile_basis(set.px.data(), todo.data(), static_cast<int>(todo.size()), limbs, blur,
                     ws.scratch, set.basis.data()))
    return false;
  double A[4][7] = {}, b[4] = {};
  for (int i = first; i < end; ++i) {
    const FitPixel& p = set.px[i];
    const ProfileBasis& bs = set.basis[i];
    const double v[7] = {1.0, p.s, p.a, bs.v[0], bs.v[1], bs.v[2], bs.v[3]};
    for (int r = 0; r < 4; ++r) {
      for (int j = 0; j < 7; ++j) A[r][j] += bs.v[r] * v[j];
      b[r] += p.grey * bs.v[r];
    }
  }
  Mat7 A_ll;  // lower triangle
  A_ll.topLeftCorner<3, 3>() = set.A0[k];
  Vec7 b_l;
  b_l.head<3>() = set.b0[k];
  for (int r = 0; r < 4; ++r) {
    for (int j = 0; j <= 3 + r; ++j) A_ll(3 + r, j) = A[r][j];
    b_l[3 + r] = b[r];
  }
  const Eigen::LDLT<Mat7, Eigen::Lower> ldlt(A_ll);
  const Vec7 c = ldlt.solve(b_l);
  if (!c.allFinite()) return false;
  // Residuals and the Jacobian, then their sums (apart, as above).
  const Eigen::Vector2d &n1 = limbs.n1, &n2 = limbs.n2;
  for (int i = first; i < end; ++i) {
    const FitPixel& p = set.px[i];
    const ProfileBasis& bs = set.basis[i];
    const double r = p.grey - (c[0] + c[1] * p.s + c[2] * p.a + c[3] * bs.v[0] + c[4] * bs.v[1] +
                               c[5] * bs.v[2] + c[6] * bs.v[3]);
    double dI_e1 = c[6] * p.a * bs.d_e1[0], dI_e2 = c[6] * p.a * bs.d_e2[0],
           dI_s = c[6] * p.a * bs.d_sigma[0];
    for (int m = 0; m < 3; ++m) {
      dI_e1 += c[3 + m] * bs.d_e1[m];
      dI_e2 += c[3 + m] * bs.d_e2[m];
      dI_s += c[3 + m] * bs.d_sigma[m];
    }
    // e1 = s - d1, e2 = s + d2; d d_j / d offset_j = f, d d_j / d angle_j = d_x_j.
    const double d_x1 = -f * (n1.x() * p.r1y - n1.y() * p.r1x);
    const double d_x2 = -f * (n2.x() * p.r2y - n2.y() * p.r2x);
    const double dI_d1 = -dI_e1, dI_d2 = dI_e2;
    res[i] = r;
    jac[i] << dI_d1 * f, dI_d1 * d_x1, dI_d2 * f, dI_d2 * d_x2, dI_s;
  }
  double A_lg[7][5] = {};
  for (int i = first; i < end; ++i) {
    const FitPixel& p = set.px[i];
    const ProfileBasis& bs = set.basis[i];
    const double r = res[i];
    const double* J = jac[i].data();
    cost += r * r;
    for (int q = 0; q < 5; ++q) {
      for (int j = 0; j <= q; ++j) S[q][j] += J[q] * J[j];
      rhs[q] += r * J[q];
    }
    const double v[7] = {1.0, p.s, p.a, bs.v[0], bs.v[1], bs.v[2], bs.v[3]};
    for (int m = 0; m < 7; ++m)
      for (int q = 0; q < 5; ++q) A_lg[m][q] += v[m] * J[q];
  }
  const Mat75 A_lg_k = Eigen::Map<const Eigen::Matrix<double, 7, 5, Eigen::RowMajor>>(&A_lg[0][0]);
  K[k] = ldlt.solve(A_lg_k);
  const Mat5 schur = A_lg_k.transpose() * K[k];
  for (int q = 0; q < 5; ++q)
    for (int j = 0; j <= q; ++j) S[q][j] -= schur(q, j);
  return true;
}

State Problem::evaluate(PixelSet& set, const Vec5& g, double* res_full) {
  const bool keep = &set == &ws.full, reuse = keep && coarse_done_ && coarse_g_ == g;
  double* res = keep ? res_full : ws.coarse_residual.data();
  Vec5* jac = keep ? ws.jacobian.data() : ws.coarse_jacobian.data();
  if (!keep) coarse_done_ = false;
  State st;
  st.g = g;
  if (!(g[4] > 0.15 && g[4] < 6.0)) return st;
  const Blur blur(g[4]);
  Limbs limbs;
  limbs.n1 = n_of(0, g[1]);
  limbs.n2 = n_of(1, g[3]);
  limbs.o1 = g[0];
  limbs.o2 = g[2];
  limbs.f = f;
  double S[5][5] = {}, rhs[5] = {};
  for (int k = 0; k < chunks; ++k)
    if (!evaluate_chunk(set, k, reuse, limbs, blur, res, jac, S, rhs, st.cost)) return st;
  for (int q = 0; q < 5; ++q) {
    for (int j = 0; j <= q; ++j) st.S(q, j) = st.S(j, q) = S[q][j];
    st.rhs[q] = rhs[q];
  }
  st.complete = true;
  st.ok = st.S.allFinite() && std::isfinite(st.cost);
  if (!keep) {
    coarse_done_ = true;
    coarse_g_ = g;
  }
  return st;
}

bool Problem::linearised(const State& at, const Vec5& step, double& cost) {
  const Vec5 g1 = at.g + step;
  if (!(g1[4] > 0.15 && g1[4] < 6.0)) return false;
  const Eigen::Vector2d n1 = n_of(0, g1[1]), n2 = n_of(1, g1[3]);
  const PixelSet& full = ws.full;
  double* moved = ws.moved.data();
  const Vec5* jacobian = ws.jacobian.data();
  cost = 0.0;
  for (int k = 0; k < chunks; ++k) {
    const Vec7 Kd = ws.K[k] * step;
    for (int i = full.begin[k]; i < full.begin[k + 1]; ++i) {
      const FitPixel& p = full.px[i];
      const ProfileBasis& bs = full.basis[i];
      const double d1 = -f * (n1.x() * p.r1x + n1.y() * p.r1y - g1[0]);
      const double d2 = -f * (n2.x() * p.r2x + n2.y() * p.r2y - g1[2]);
      const double h = -0.5 * (d1 + d2);
      if (!(h > 0.25) || g1[4] > DomeTable::kKappaMax * h) return false;
      const double r = residual[i] - jacobian[i].dot(step) +
                       (Kd[0] + Kd[1] * p.s + Kd[2] * p.a + Kd[3] * bs.v[0] + Kd[4] * bs.v[1] +
                        Kd[5] * bs.v[2] + Kd[6] * bs.v[3]);
      moved[i] = r;
      cost += r * r;
    }
  }
  return std::isfinite(cost);
}

/// Whether no limb end (within `reach`, normalised, of limb 1's centre) moves by `tol` px
/// or more under `step`, nor the blur.
bool small(const Vec5& step, double tol, double reach, double f) {
  return (std::abs(step[0]) + std::abs(step[1]) * reach) * f < tol &&
         (std::abs(step[2]) + std::abs(step[3]) * reach) * f < tol && std::abs(step[4]) < tol;
}

/// Levenberg-Marquardt on every 4th pixel, converged when no limb end moves 3e-3 px.
std::optional<State> fit_coarse(Problem& problem, double sigma0, double reach) {
  Vec5 g;
  g << 0.0, 0.0, 0.0, 0.0, sigma0;
  State best = problem.evaluate(problem.ws.coarse, g, nullptr);
  if (!best.ok) return std::nullopt;
  double lambda = 1e-3;
  for (int iteration = 0; iteration < 10; ++iteration) {
    Mat5 A = best.S;
    A.diagonal() *= 1.0 + lambda;
    const Vec5 step = A.ldlt().solve(best.rhs);
    if (!step.allFinite()) return std::nullopt;
    if (small(step, 3e-3, reach, problem.f)) break;
    const State next = problem.evaluate(problem.ws.coarse, best.g + step, nullptr);
    if (next.ok && next.cost <= best.cost) {
      best = next;
      lambda = std::max(lambda * 0.1, 1e-6);
    } else {
      lambda *= 10.0;
      if (lambda > 1e4) break;
    }
  }
  return best;
}

/// Then one step on all pixels. The first stage has converged to 3e-3 px; a step that
/// moves no limb end by more than kLinearPx nor the blur by more than kLinearSigma is
/// one over which the model is linear: its cost and residuals are then the linearised
/// ones (variable projection: r - J_red step, J_red = J - V A_ll^-1 A_lg), and the Schur
/// complement (hence the covariance) the one at its start. A longer step is evaluated.
std::optional<State> fit_full(Problem& problem, const State& coarse, double reach) {
  constexpr double kLinearPx = 0.05, kLinearSigma = 0.01;
  Workspace& ws = problem.ws;
  State best = problem.evaluate(ws.full, coarse.g, problem.residual);
  if (!best.ok) return std::nullopt;
  Mat5 A = best.S;
  A.diagonal() *= 1.0 + 1e-3;
  const Vec5 step = A.ldlt().solve(best.rhs);
  if (!step.allFinite()) return std::nullopt;
  const Vec5 g1 = best.g + step;
  if (small(step, 1e-3, reach, problem.f)) return best;  // converged
  if (small(step, kLinearPx, reach, problem.f) && std::abs(step[4]) < kLinearSigma) {
    double cost = 0.0;
    if (problem.linearised(best, step, cost) && cost <= best.cost) {
      best.g = g1;
      best.cost = cost;
      std::swap(ws.residual, ws.moved);
      problem.residual = ws.residual.data();
    }
    return best;
  }
  // The residuals of the last complete evaluation, taken or not (for the stations).
  const State next = problem.evaluate(ws.full, g1, ws.moved.data());
  if (next.complete) {
    std::swap(ws.residual, ws.moved);
    problem.residual = ws.residual.data();
  }
  if (next.ok && next.cost <= best.cost) best = next;
  return best;
}

}  // namespace

std::optional<ProfileFit> fit_profile(const std::vector<StripPixel>& pixels, int chunks,
                                      const LineFit& l1, const LineFit& l2, double f,
                                      double sigma0) {
  // Clipped grey levels are not the model's: a saturated rod's limbs come out up to a
  // quarter pixel off (test_legs_profile), so the gradient-peak lines are kept instead.
  const auto clipped = std::count_if(pixels.begin(), pixels.end(), [](const StripPixel& p) {
    return p.grey <= 0.0 || p.grey >= 255.0;
  });
  if (static_cast<double>(clipped) > kMaxClippedFraction * static_cast<double>(pixels.size()))
    return std::nullopt;
  thread_local Workspace ws;
  Problem problem(ws, pixels, chunks, l1, l2, f);
  double reach = 0.0;  // normalised, from limb 1's centre to the farthest pixel
  for (const StripPixel& p : pixels) reach = std::max(reach, (p.x - l1.centre).norm());
  const std::optional<State> coarse = fit_coarse(problem, sigma0, reach);
  if (!coarse) return std::nullopt;
  const std::optional<State> full = fit_full(problem, *coarse, reach);
  if (!full) return std::nullopt;
  const State& best = *full;
  const int dof = static_cast<int>(pixels.size()) - 5 - 7 * chunks;
  if (dof < 10) return std::nullopt;
  // The offsets may not move the limbs by more than a pixel from the edge fit.
  if (std::abs(best.g[0]) * f > 1.5 || std::abs(best.g[2]) * f > 1.5) return std::nullopt;
  ProfileFit fit;
  fit.rms = std::sqrt(best.cost / dof);
  const Mat5 cov = fit.rms * fit.rms * best.S.inverse();
  if (!cov.allFinite() || cov.diagonal().minCoeff() <= 0.0) return std::nullopt;
  fit.cov = cov.topLeftCorner<4, 4>();
  fit.sigma_px = best.g[4];
  fit.pixels = static_cast<int>(pixels.size());
  fit.residual.resize(pixels.size());  // in strip order
  for (std::size_t i = 0; i < ws.full.px.size(); ++i)
    fit.residual[static_cast<std::size_t>(ws.full.px[i].index)] = problem.residual[i];
  const LineFit* lines[2] = {&l1, &l2};
  for (int j = 0; j < 2; ++j) {
    LineFit& l = fit.limb[j];
    l = *lines[j];
    l.n = problem.n_of(j, best.g[2 * j + 1]);
    l.centre = lines[j]->centre + best.g[2 * j] * l.n;
    l.rho = l.n.dot(l.centre);
  }
  return fit;
}

}  // namespace pmcal::legs
