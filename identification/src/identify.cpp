#include "pmcal/identification/identify.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <ceres/ceres.h>
#include <Eigen/SVD>

#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"

namespace pmcal {

namespace {

/// Aborts a solve once a signal was received (pmcal/core/interrupt.hpp).
class InterruptCallback : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return interrupt_signal() != 0 ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// A ResidualBlock as a Ceres cost function over the xi block and, if any, the nuisance block.
class BlockCost final : public ceres::CostFunction {
 public:
  BlockCost(ResidualBlock block, int residuals, int p, int nu) : block_(std::move(block)), nu_(nu) {
    set_num_residuals(residuals);
    mutable_parameter_block_sizes()->push_back(p);
    if (nu > 0) mutable_parameter_block_sizes()->push_back(nu);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int p = parameter_block_sizes()[0];
    const Eigen::VectorXd xi = Eigen::Map<const Eigen::VectorXd>(parameters[0], p);
    const Eigen::VectorXd nu = nu_ > 0 ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(parameters[1], nu_))
                                       : Eigen::VectorXd();
    const bool want_xi = jacobians && jacobians[0];
    const bool want_nu = jacobians && nu_ > 0 && jacobians[1];
    Eigen::MatrixXd J_xi, J_nu;
    Eigen::VectorXd r;
    try {
      r = block_(xi, nu, want_xi ? &J_xi : nullptr, want_nu ? &J_nu : nullptr);
    } catch (const WorkspaceError&) {
      return false;  // a trial step left the workspace: Ceres shortens it
    } catch (const NumericalError&) {
      return false;  // e.g. a DKM that did not converge at a trial step
    }
    if (r.size() != num_residuals() || !r.allFinite()) return false;
    Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()) = r;
    if (want_xi) Eigen::Map<RowMajor>(jacobians[0], num_residuals(), p) = J_xi;
    if (want_nu) Eigen::Map<RowMajor>(jacobians[1], num_residuals(), nu_) = J_nu;
    return true;
  }

 private:
  ResidualBlock block_;
  int nu_;
};

ceres::LossFunction* make_loss(const IdentifyOptions& options) {
  if (options.robust_loss.empty()) return nullptr;
  if (options.robust_loss == "huber") return new ceres::HuberLoss(options.robust_scale);
  if (options.robust_loss == "cauchy") return new ceres::CauchyLoss(options.robust_scale);
  throw InputError(fmt::format("unknown robust loss '{}' (expected huber or cauchy)", options.robust_loss));
}

ceres::LossFunction* make_group_loss(const IdentifyOptions& options) {
  if (options.group_loss.empty()) return nullptr;
  IdentifyOptions o;
  o.robust_loss = options.group_loss;
  o.robust_scale = options.group_loss_scale;
  return make_loss(o);
}

/// `block` with its residuals and Jacobians multiplied by `w`.
ResidualBlock weighted(ResidualBlock block, double w) {
  if (w == 1.0) return block;
  return [block = std::move(block), w](const Eigen::VectorXd& xi, const Eigen::VectorXd& nu,
                                       Eigen::MatrixXd* dr_dxi, Eigen::MatrixXd* dr_dnu) {
    const Eigen::VectorXd r = block(xi, nu, dr_dxi, dr_dnu);
    if (dr_dxi) *dr_dxi *= w;
    if (dr_dnu && dr_dnu->size() > 0) *dr_dnu *= w;
    return Eigen::VectorXd(w * r);
  };
}

/// `blocks` with each group's weight, and in `robust` which take the group loss.
std::vector<ResidualBlock> with_groups(std::vector<ResidualBlock> blocks,
                                       const std::vector<BlockGroup>* groups, std::vector<bool>& robust) {
  robust.assign(blocks.size(), false);
  if (!groups) return blocks;
  for (const BlockGroup& g : *groups) {
    assert(g.first + g.count <= blocks.size());
    for (std::size_t b = g.first; b < g.first + g.count; ++b) {
      blocks[b] = weighted(blocks[b], g.weight);
      robust[b] = g.robust;
    }
  }
  return blocks;
}

/// Upper or lower 1 % point of a chi-square of `dof` degrees of freedom (Wilson-Hilferty).
double chi_square_point(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(std::max(0.0, 1.0 - a + z * std::sqrt(a)), 3);
}
constexpr double kZ99 = 2.3263;  // standard normal's 99 % point

std::vector<std::string> free_names(const ParameterSet& geometry) {
  std::vector<std::string> names;
  for (std::size_t i : geometry.free_indices()) names.push_back(geometry.info()[i].name);
  return names;
}

Eigen::MatrixXd select_columns(const Eigen::MatrixXd& A, const std::vector<std::size_t>& columns) {
  Eigen::MatrixXd out(A.rows(), static_cast<Eigen::Index>(columns.size()));
  for (std::size_t i = 0; i < columns.size(); ++i)
    out.col(static_cast<Eigen::Index>(i)) = A.col(static_cast<Eigen::Index>(columns[i]));
  return out;
}

/// Per-group figures at the solution: chi-square of the unweighted residuals, and the
/// dof share from the rows' redundancy numbers 1 - diag(A (A^T A)^-1 A^T) = 1 - |U_i|^2.
std::vector<GroupFit> group_fits(const std::vector<BlockGroup>& groups, const std::vector<double>& chi2,
                                 const std::vector<int>& sizes, const Eigen::MatrixXd& U,
                                 const std::vector<int>& downweighted) {
  const Eigen::VectorXd hat = U.rowwise().squaredNorm();
  std::vector<Eigen::Index> row_of(sizes.size() + 1, 0);
  for (std::size_t b = 0; b < sizes.size(); ++b) row_of[b + 1] = row_of[b] + sizes[b];
  std::vector<GroupFit> out;
  for (const BlockGroup& g : groups) {
    GroupFit f{g.name, static_cast<int>(g.count), 0, 0, 0, 0, g.weight, {}};
    for (std::size_t b = g.first; b < g.first + g.count; ++b) {
      f.residuals += sizes[b];
      f.chi2 += chi2[b] / (g.weight * g.weight);
      for (Eigen::Index i = row_of[b]; i < row_of[b + 1]; ++i) f.redundancy += 1 - hat[i];
      if (std::find(downweighted.begin(), downweighted.end(), static_cast<int>(b)) != downweighted.end())
        f.downweighted.push_back(b - g.first < g.labels.size() ? g.labels[b - g.first]
                                                              : fmt::format("block {}", b - g.first));
    }
    f.variance_factor = f.redundancy > 0 ? f.chi2 / f.redundancy : 0.0;
    out.push_back(std::move(f));
  }
  return out;
}

/// A variance factor outside [0.5, 2], naming the groups outside it; in a mixture, also
/// one group's alone.
std::vector<std::string> variance_warnings(const Identification& id, bool scaled) {
  const auto far = [](double vf) { return vf > 0 && (vf < 0.5 || vf > 2.0); };
  std::vector<std::string> out;
  if (far(id.variance_factor)) {
    std::string who;
    for (const GroupFit& g : id.groups)
      if (far(g.variance_factor))
        who += fmt::format("{}'{}' {:.3g}", who.empty() ? "" : ", ", g.name, g.variance_factor);
    out.push_back(fmt::format(
        "variance factor {:.3g} is far from 1 (outside [0.5, 2]): the noise model does not fit the "
        "data{}; the standard deviations are {}",
        id.variance_factor, who.empty() ? "" : fmt::format(" (by term: {})", who),
        scaled ? "scaled by its square root" : "not scaled (ask for it: --scale-sd)"));
  } else if (id.groups.size() > 1) {
    for (const GroupFit& g : id.groups)
      if (far(g.variance_factor))
        out.push_back(fmt::format("the '{}' term's variance factor is {:.3g} (outside [0.5, 2]) in a total of {:.3g}",
                                  g.name, g.variance_factor, id.variance_factor));
  }
  return out;
}

}  // namespace

bool chi_square_high(double chi2, double dof) { return dof > 0 && chi2 > chi_square_point(dof, kZ99); }
bool chi_square_low(double chi2, double dof) { return dof > 0 && chi2 < chi_square_point(dof, -kZ99); }

Eigen::MatrixXd Identification::correlation() const {
  const Eigen::VectorXd sd = standard_deviations();
  return sd.cwiseInverse().asDiagonal() * covariance * sd.cwiseInverse().asDiagonal();
}

Eigen::MatrixXd stacked_jacobian(const std::vector<ResidualBlock>& blocks,
                                 const ParameterSet& geometry, const Eigen::VectorXd& nu,
                                 Eigen::VectorXd* residuals, Eigen::MatrixXd* A_nu) {
  const std::vector<std::size_t> free = geometry.free_indices();
  std::vector<Eigen::MatrixXd> parts, parts_nu;
  std::vector<Eigen::VectorXd> values;
  Eigen::Index rows = 0;
  for (const ResidualBlock& block : blocks) {
    Eigen::MatrixXd J, J_nu;
    values.push_back(block(geometry.values(), nu, &J, &J_nu));
    parts.push_back(J);
    parts_nu.push_back(J_nu);
    rows += J.rows();
  }
  Eigen::MatrixXd A(rows, static_cast<Eigen::Index>(free.size()));
  if (residuals) residuals->resize(rows);
  if (A_nu) A_nu->setZero(rows, nu.size());
  Eigen::Index row = 0;
  for (std::size_t b = 0; b < parts.size(); ++b) {
    const Eigen::Index count = parts[b].rows();
    A.middleRows(row, count) = select_columns(parts[b], free);
    if (residuals) residuals->segment(row, count) = values[b];
    if (A_nu && nu.size() > 0 && parts_nu[b].size() > 0) A_nu->middleRows(row, count) = parts_nu[b];
    row += count;
  }
  return A;
}

IdentifiabilityReport analyse_blocks(const std::vector<ResidualBlock>& blocks,
                                     const ParameterSet& geometry, int poses,
                                     const Nuisance& nuisance) {
  PMCAL_THROW_UNLESS(!blocks.empty(), InputError, "nothing to analyse: no observations");
  Eigen::MatrixXd A_nu;
  const Eigen::MatrixXd A = stacked_jacobian(blocks, geometry, nuisance.values, nullptr, &A_nu);
  return analyse_identifiability(A, free_names(geometry), poses, nuisance.values.size() ? &A_nu : nullptr);
}

Identification identify(const ParameterSet& start, const std::vector<ResidualBlock>& given,
                        int poses, const IdentifyOptions& options, const Nuisance& nuisance,
                        const std::vector<ResidualBlock>* analysis,
                        const std::vector<BlockGroup>* groups) {
  PMCAL_THROW_UNLESS(!given.empty(), InputError, "nothing to identify from: no observations");
  std::vector<bool> robust;
  const std::vector<ResidualBlock> blocks = with_groups(given, groups, robust);
  const std::vector<std::size_t> free = start.free_indices();
  PMCAL_THROW_UNLESS(!free.empty(), InputError, "every parameter of '{}' is fixed", start.mechanism());
  const int p = static_cast<int>(start.size());
  const int nu_size = static_cast<int>(nuisance.values.size());

  Identification out;
  out.geometry = start;
  out.nuisance = nuisance;
  Eigen::MatrixXd A_nu;
  const Eigen::MatrixXd A_xi =
      stacked_jacobian(analysis ? *analysis : blocks, start, nuisance.values, nullptr, &A_nu);
  out.identifiability =
      analyse_identifiability(A_xi, free_names(start), poses, nu_size ? &A_nu : nullptr);
  PMCAL_THROW_UNLESS(out.identifiability.rank > 0, InputError,
                     "the observations identify no parameter of '{}'", start.mechanism());
  for (std::size_t b : out.identifiability.base) out.estimated.push_back(free[b]);
  if (nu_size > 0)
    out.estimated_nuisance = analyse_identifiability(A_nu, nuisance.names, poses).base;

  Eigen::VectorXd xi = start.values();
  Eigen::VectorXd nu = nuisance.values;
  ceres::Problem problem;
  std::vector<int> sizes;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const int size = static_cast<int>(blocks[b](xi, nu, nullptr, nullptr).size());
    auto* cost = new BlockCost(blocks[b], size, p, nu_size);
    ceres::LossFunction* loss =
        robust[b] && options.robust_loss.empty() ? make_group_loss(options) : make_loss(options);
    if (nu_size > 0)
      problem.AddResidualBlock(cost, loss, xi.data(), nu.data());
    else
      problem.AddResidualBlock(cost, loss, xi.data());
    sizes.push_back(size);
    out.residuals += size;
  }
  // Hold what the data cannot determine at its start value.
  const auto hold = [&](double* block, int size, const std::vector<std::size_t>& estimated) {
    std::vector<int> constant;
    for (int i = 0; i < size; ++i)
      if (std::find(estimated.begin(), estimated.end(), static_cast<std::size_t>(i)) == estimated.end())
        constant.push_back(i);
    if (static_cast<int>(constant.size()) == size)
      problem.SetParameterBlockConstant(block);
    else if (!constant.empty())
      problem.SetManifold(block, new ceres::SubsetManifold(size, constant));
  };
  hold(xi.data(), p, out.estimated);
  for (std::size_t i : out.estimated) {
    const ParameterInfo& info = start.info()[i];
    const double v = xi[static_cast<Eigen::Index>(i)];
    PMCAL_THROW_UNLESS(v > info.lower && v < info.upper, InputError,
                       "start value {} of parameter '{}' is outside its bounds ({}, {})", v, info.name,
                       info.lower, info.upper);
    if (std::isfinite(info.lower)) problem.SetParameterLowerBound(xi.data(), static_cast<int>(i), info.lower);
    if (std::isfinite(info.upper)) problem.SetParameterUpperBound(xi.data(), static_cast<int>(i), info.upper);
  }
  if (nu_size > 0) hold(nu.data(), nu_size, out.estimated_nuisance);

  // Trial steps that leave the workspace are rejected by design (BlockCost returns
  // false); keep Ceres from logging a warning for each of them.
  if (FLAGS_minloglevel < google::GLOG_ERROR) FLAGS_minloglevel = google::GLOG_ERROR;
  ceres::Solver::Options solver;
  solver.logging_type = ceres::SILENT;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = 1e-14;
  solver.parameter_tolerance = 1e-14;
  solver.gradient_tolerance = 1e-16;
  solver.num_threads = 1;
  // SIGINT/SIGTERM: the solver stops at the next iteration, and the run unwinds.
  InterruptCallback interrupt_callback;
  solver.callbacks.push_back(&interrupt_callback);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  throw_if_interrupted();
  PMCAL_THROW_UNLESS(summary.IsSolutionUsable() && xi.allFinite() && nu.allFinite(), NumericalError,
                     "identification of '{}' failed: {}", start.mechanism(), summary.message);
  out.solver_report = summary.BriefReport();
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.geometry.values() = xi;
  out.nuisance.values = nu;
  for (std::size_t i : out.estimated) {
    const ParameterInfo& info = start.info()[i];
    const double v = xi[static_cast<Eigen::Index>(i)];
    const double margin = 1e-9 * std::max(1.0, std::abs(v));
    if (v - info.lower < margin || info.upper - v < margin) out.at_bounds.push_back(info.name);
  }

  // Covariance of everything estimated at the solution, (A^T A)^-1 by SVD; the
  // geometry's part is reported.
  Eigen::MatrixXd A_nu_final;
  const Eigen::MatrixXd A_free = stacked_jacobian(blocks, out.geometry, nu, nullptr, &A_nu_final);
  const Eigen::MatrixXd A_est_xi = select_columns(A_free, out.identifiability.base);
  const Eigen::MatrixXd A_est_nu = select_columns(A_nu_final, out.estimated_nuisance);
  Eigen::MatrixXd A(A_free.rows(), A_est_xi.cols() + A_est_nu.cols());
  A << A_est_xi, A_est_nu;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  PMCAL_THROW_UNLESS(s.minCoeff() > 1e-12 * s.maxCoeff(), NumericalError,
                     "the identified parameters of '{}' are not identifiable at the solution",
                     start.mechanism());
  const Eigen::MatrixXd full =
      svd.matrixV() * s.cwiseAbs2().cwiseInverse().asDiagonal() * svd.matrixV().transpose();
  const Eigen::Index r_xi = A_est_xi.cols();
  out.covariance = full.topLeftCorner(r_xi, r_xi);
  const int dof = out.residuals - static_cast<int>(A.cols());
  out.variance_factor = dof > 0 ? 2 * out.final_cost / dof : 0.0;

  for (const Combination& c : out.identifiability.identifiable) {
    IdentifiedCombination ic{c, 0, 0};
    Eigen::VectorXd cb(r_xi);
    for (Eigen::Index i = 0; i < r_xi; ++i)
      cb[i] = c.vector({start.info()[out.estimated[static_cast<std::size_t>(i)]].name})[0];
    for (const auto& [name, coefficient] : c.terms)
      ic.value += coefficient * xi[static_cast<Eigen::Index>(start.index(name))];
    ic.sd = std::sqrt(cb.dot(out.covariance * cb));
    out.combinations.push_back(ic);
  }

  // Both losses weigh a block below one once its squared norm exceeds scale^2.
  std::vector<double> chi2(blocks.size());
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    chi2[b] = blocks[b](xi, nu, nullptr, nullptr).squaredNorm();
    const bool by_all = !options.robust_loss.empty();
    const bool by_group = robust[b] && !options.group_loss.empty() && !by_all;
    const double scale = by_all ? options.robust_scale : options.group_loss_scale;
    if ((by_all || by_group) && chi2[b] > scale * scale) out.downweighted.push_back(static_cast<int>(b));
  }
  if (groups) out.groups = group_fits(*groups, chi2, sizes, svd.matrixU(), out.downweighted);
  out.warnings = variance_warnings(out, options.scale_sd);
  if (options.scale_sd && out.variance_factor > 0) {
    out.covariance *= out.variance_factor;
    for (IdentifiedCombination& c : out.combinations) c.sd *= std::sqrt(out.variance_factor);
    out.sd_scaled = true;
  }
  return out;
}

}  // namespace pmcal
