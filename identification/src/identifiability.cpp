#include "pmcal/identification/identifiability.hpp"

#include <cmath>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "pmcal/core/error.hpp"

namespace pmcal {

namespace {

constexpr double kCoefficientZero = 1e-9;

std::string coefficient_text(double c, bool first) {
  const double a = std::abs(c);
  std::string sign = c < 0 ? (first ? "-" : " - ") : (first ? "" : " + ");
  if (std::abs(a - 1.0) < 1e-9) return sign;
  return fmt::format("{}{:.6g}*", sign, a);
}

/// Reduced row echelon form of M in place (columns pivoted in their order);
/// returns the pivot columns.
std::vector<std::size_t> reduce(Eigen::MatrixXd& M) {
  std::vector<std::size_t> pivots;
  Eigen::Index row = 0;
  for (Eigen::Index col = 0; col < M.cols() && row < M.rows(); ++col) {
    Eigen::Index best;
    const double magnitude = M.col(col).tail(M.rows() - row).cwiseAbs().maxCoeff(&best);
    if (magnitude < 1e-7) continue;
    best += row;
    M.row(row).swap(M.row(best));
    M.row(row) /= M(row, col);
    for (Eigen::Index r = 0; r < M.rows(); ++r)
      if (r != row) M.row(r) -= M(r, col) * M.row(row);
    pivots.push_back(static_cast<std::size_t>(col));
    ++row;
  }
  M.conservativeResize(row, Eigen::NoChange);
  return pivots;
}

Combination combination(const Eigen::VectorXd& coefficients, const std::vector<std::string>& names) {
  Combination c;
  for (Eigen::Index j = 0; j < coefficients.size(); ++j)
    if (std::abs(coefficients[j]) > kCoefficientZero) c.terms.emplace_back(names[j], coefficients[j]);
  return c;
}

/// Combinations spanning the row space of B (rows), in reduced echelon form.
std::vector<Combination> combinations_of(Eigen::MatrixXd B, const std::vector<std::string>& names,
                                         std::vector<std::size_t>* pivots_out = nullptr) {
  const std::vector<std::size_t> pivots = reduce(B);
  if (pivots_out) *pivots_out = pivots;
  std::vector<Combination> out;
  for (Eigen::Index r = 0; r < B.rows(); ++r) out.push_back(combination(B.row(r).transpose(), names));
  return out;
}

}  // namespace

std::string Combination::text() const {
  if (terms.empty()) return "0";
  std::string out;
  for (std::size_t i = 0; i < terms.size(); ++i)
    out += coefficient_text(terms[i].second, i == 0) + terms[i].first;
  return out;
}

Eigen::VectorXd Combination::vector(const std::vector<std::string>& names) const {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(names.size()));
  for (const auto& [name, c] : terms)
    for (std::size_t j = 0; j < names.size(); ++j)
      if (names[j] == name) v[static_cast<Eigen::Index>(j)] = c;
  return v;
}

IdentifiabilityReport analyse_identifiability(const Eigen::MatrixXd& A,
                                              const std::vector<std::string>& names, int poses,
                                              const Eigen::MatrixXd* nuisance, double tolerance) {
  assert(A.cols() == static_cast<Eigen::Index>(names.size()));
  PMCAL_THROW_UNLESS(A.allFinite(), NumericalError,
                     "the identification Jacobian has non-finite entries");
  IdentifiabilityReport report;
  report.parameters = names;
  report.poses = poses;
  Eigen::MatrixXd Ap = A;
  if (nuisance && nuisance->cols() > 0) {
    // Remove what the nuisance unknowns can explain: A <- (I - Q Q^T) A, Q spanning them.
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(*nuisance);
    const Eigen::MatrixXd Q =
        Eigen::MatrixXd(qr.householderQ()).leftCols(qr.rank());
    Ap -= Q * (Q.transpose() * A);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ap, Eigen::ComputeFullV);
  report.singular_values = svd.singularValues();
  const double s1 = report.singular_values.size() ? report.singular_values[0] : 0.0;
  for (Eigen::Index i = 0; i < report.singular_values.size(); ++i)
    if (s1 > 0 && report.singular_values[i] > tolerance * s1) ++report.rank;
  const Eigen::Index p = A.cols(), r = report.rank;
  const Eigen::MatrixXd V = svd.matrixV();

  report.identifiable = combinations_of(V.leftCols(r).transpose(), names, &report.base);
  // Null space from the echelon form: each non-base parameter j gives e_j - sum_i R_ij e_base_i.
  Eigen::MatrixXd R = V.leftCols(r).transpose();
  reduce(R);
  std::vector<bool> is_base(static_cast<std::size_t>(p), false);
  for (std::size_t b : report.base) is_base[b] = true;
  for (Eigen::Index j = 0; j < p; ++j) {
    if (is_base[static_cast<std::size_t>(j)]) continue;
    Eigen::VectorXd v = Eigen::VectorXd::Zero(p);
    v[j] = 1.0;
    for (Eigen::Index i = 0; i < r; ++i) v[static_cast<Eigen::Index>(report.base[i])] = -R(i, j);
    report.unidentifiable.push_back(combination(v, names));
  }

  if (r > 0) {
    Eigen::MatrixXd Ab(Ap.rows(), r);
    for (Eigen::Index i = 0; i < r; ++i) Ab.col(i) = Ap.col(static_cast<Eigen::Index>(report.base[i]));
    const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(Ab).singularValues();
    double log_product = 0;
    for (Eigen::Index i = 0; i < r; ++i) log_product += std::log(s[i]);
    report.indices.O1 = std::exp(log_product / static_cast<double>(r)) / std::sqrt(std::max(poses, 1));
    report.indices.O2 = s[r - 1] / s[0];
    report.indices.O3 = s[r - 1];
    report.indices.O4 = s[r - 1] * s[r - 1] / s[0];
  }
  return report;
}

Eigen::MatrixXd identifiable_basis(const IdentifiabilityReport& report) {
  Eigen::MatrixXd B(report.parameters.size(), report.identifiable.size());
  for (std::size_t i = 0; i < report.identifiable.size(); ++i)
    B.col(static_cast<Eigen::Index>(i)) = report.identifiable[i].vector(report.parameters);
  if (B.cols() == 0) return B;
  return Eigen::HouseholderQR<Eigen::MatrixXd>(B).householderQ() *
         Eigen::MatrixXd::Identity(B.rows(), B.cols());
}

std::vector<Combination> lost_combinations(const IdentifiabilityReport& reference,
                                           const IdentifiabilityReport& actual) {
  assert(reference.parameters == actual.parameters);
  const Eigen::MatrixXd Vr = identifiable_basis(reference), Va = identifiable_basis(actual);
  // Part of the reference space that the actual space does not contain.
  const Eigen::MatrixXd residual = Vr - Va * (Va.transpose() * Vr);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(residual, Eigen::ComputeThinU);
  std::vector<Eigen::VectorXd> lost;
  for (Eigen::Index i = 0; i < svd.singularValues().size(); ++i)
    if (svd.singularValues()[i] > 1e-6) lost.push_back(svd.matrixU().col(i));
  if (lost.empty()) return {};
  Eigen::MatrixXd L(lost.size(), reference.parameters.size());
  for (std::size_t i = 0; i < lost.size(); ++i) L.row(static_cast<Eigen::Index>(i)) = lost[i].transpose();
  return combinations_of(L, reference.parameters);
}

}  // namespace pmcal
