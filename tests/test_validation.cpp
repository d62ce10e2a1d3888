// Validation figures (section IV.D) on noise-free simulated I4 data, against
// values computed here directly from the kinematics.
#include <cmath>
#include <random>

#include "i4_kernel.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/identification/validation.hpp"
#include "pmcal_catch.hpp"

using pmcal::Sample;

namespace {

const pmcal::i4::I4Model kModel;

Eigen::Isometry3d X_CB() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(1.5, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.2, -0.5, 2.1);
  return X;
}

/// X_ET: the board 5 cm below E, tilted; only its origin p_ET enters the figures.
Eigen::Isometry3d X_ET() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.02, -0.01, -0.05);
  return X;
}

Sample observe(const Eigen::VectorXd& xi, const Eigen::VectorXd& X, const std::string& image,
               const std::string& set) {
  Sample s;
  s.image = image;
  s.set = set;
  s.q = kModel.ikm(xi, X);
  s.board.emplace();
  s.board->X_CT = X_CB() * kModel.end_effector(xi, X) * X_ET();
  return s;
}

struct Session {
  std::vector<Eigen::VectorXd> poses;  // true poses of the validation samples with a board
  std::vector<Sample> samples;
};

/// 12 validation poses (one without board), plus samples of other sets around them.
Session validation_session(const Eigen::VectorXd& xi) {
  std::mt19937_64 rng(7);
  Session s;
  pmcal::ParameterSet geometry = kModel.nominal();
  geometry.values() = xi;
  s.poses = pmcal::sample_workspace(kModel, geometry, 12, rng);
  REQUIRE(s.poses.size() == 12);
  s.samples.push_back(observe(xi, s.poses[3], "other", "identification"));
  for (std::size_t k = 0; k < s.poses.size(); ++k) {
    s.samples.push_back(observe(xi, s.poses[k], "v" + std::to_string(k), "validation"));
    if (k == 5) {
      s.samples.push_back(observe(xi, s.poses[0], "no_board", "validation"));
      s.samples.back().board.reset();
    }
  }
  return s;
}

Eigen::VectorXd longer_legs(const Eigen::VectorXd& xi) {
  Eigen::VectorXd other = xi;
  other[pmcal::i4::I4Kernel::L] += 1e-3;
  return other;
}

/// Samples of set "line" at positions `points`, with T varying (it does not move E).
std::vector<Sample> line_samples(const Eigen::VectorXd& xi, const std::vector<Eigen::Vector3d>& points) {
  std::vector<Sample> samples;
  for (std::size_t k = 0; k < points.size(); ++k) {
    Eigen::VectorXd X(4);
    X << points[k], 0.03 * std::sin(double(k));
    samples.push_back(observe(xi, X, "l" + std::to_string(k), "line"));
  }
  return samples;
}

}  // namespace

TEST_CASE("Gap statistics: count, mean, RMS and largest magnitude", "[validation]") {
  const auto st = pmcal::gap_statistics({1.0, -3.0, 2.0});
  CHECK(st.count == 3);
  CHECK(st.mean == Approx(0.0).margin(1e-15));
  CHECK(st.rms == Approx(std::sqrt(14.0 / 3.0)));
  CHECK(st.max_abs == 3.0);
}

TEST_CASE("Noise-free displacements and the true geometry give zero gaps", "[validation]") {
  const Eigen::VectorXd xi = kModel.nominal().values();
  const Session s = validation_session(xi);
  const auto gaps = pmcal::displacement_gaps(kModel, xi, s.samples, "validation", X_ET().translation());
  REQUIRE(gaps.pairs.size() == 11);  // 12 board poses; the board-less sample is skipped
  CHECK(gaps.stats.count == 11);
  CHECK(gaps.pairs[5].from == "v5");
  CHECK(gaps.pairs[5].to == "v6");
  for (const auto& g : gaps.pairs) {
    CHECK(std::abs(g.gap) < 1e-12);
    CHECK(g.measured > 1e-3);
  }
  CHECK(gaps.stats.rms < 1e-12);
  CHECK(gaps.stats.max_abs < 1e-12);
}

TEST_CASE("Gaps with L + 1 mm match those computed from the kinematics directly", "[validation]") {
  const Eigen::VectorXd xi = kModel.nominal().values(), other = longer_legs(xi);
  const Session s = validation_session(xi);
  const Eigen::Vector3d p_ET = X_ET().translation();

  // Expected: measured from the true poses in R_B (not from the camera), predicted
  // from the DKM with the other geometry.
  std::vector<double> expected;
  for (std::size_t k = 0; k + 1 < s.poses.size(); ++k) {
    const auto p_BT = [&](const Eigen::VectorXd& g, const Eigen::VectorXd& X) {
      return Eigen::Vector3d(kModel.end_effector(g, X) * p_ET);
    };
    const double measured = (p_BT(xi, s.poses[k + 1]) - p_BT(xi, s.poses[k])).norm();
    const Eigen::VectorXd X0 = kModel.dkm(other, kModel.ikm(xi, s.poses[k]));
    const Eigen::VectorXd X1 = kModel.dkm(other, kModel.ikm(xi, s.poses[k + 1]));
    expected.push_back(measured - (p_BT(other, X1) - p_BT(other, X0)).norm());
  }
  double mean = 0, sum2 = 0;
  for (double g : expected) mean += g / expected.size(), sum2 += g * g;
  const double rms = std::sqrt(sum2 / expected.size());

  const auto gaps = pmcal::displacement_gaps(kModel, other, s.samples, "validation", p_ET);
  REQUIRE(gaps.pairs.size() == expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k)
    CHECK(gaps.pairs[k].gap == Approx(expected[k]).margin(1e-13));
  CHECK(rms > 1e-5);  // a millimetre on L shows
  CHECK(gaps.stats.rms == Approx(rms).margin(1e-13));
  CHECK(gaps.stats.mean == Approx(mean).margin(1e-13));
}

TEST_CASE("Prediction errors on held-out poses", "[validation]") {
  const Eigen::VectorXd xi = kModel.nominal().values(), other = longer_legs(xi);
  const Session s = validation_session(xi);
  const Eigen::Vector3d p_ET = X_ET().translation();
  const Eigen::Isometry3d X_BC = X_CB().inverse();

  const auto exact = pmcal::prediction_errors(kModel, xi, s.samples, X_BC, "validation", p_ET);
  CHECK(exact.stats.count == 12);
  CHECK(exact.stats.max_abs < 1e-12);

  const auto off = pmcal::prediction_errors(kModel, other, s.samples, X_BC, "validation", p_ET);
  REQUIRE(off.samples.size() == 12);
  double sum2 = 0, largest = 0;
  for (std::size_t k = 0; k < s.poses.size(); ++k) {
    const Eigen::VectorXd X = kModel.dkm(other, kModel.ikm(xi, s.poses[k]));
    const double e = (kModel.end_effector(xi, s.poses[k]) * p_ET - kModel.end_effector(other, X) * p_ET).norm();
    CHECK(off.samples[k].error == Approx(e).margin(1e-13));
    sum2 += e * e;
    largest = std::max(largest, e);
  }
  CHECK(off.stats.rms == Approx(std::sqrt(sum2 / 12)).margin(1e-13));
  CHECK(off.stats.max_abs == Approx(largest).margin(1e-13));
  CHECK(off.stats.rms > 1e-4);
}

TEST_CASE("Poses on a straight line have zero straightness", "[validation]") {
  const Eigen::VectorXd xi = kModel.nominal().values();
  const Eigen::Vector3d p0(0.75, 0.0, -0.6), d = Eigen::Vector3d(0.8, 0.3, 0.5).normalized();
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k <= 20; ++k) points.push_back(p0 + (-0.2 + 0.02 * k) * d);
  const auto line = pmcal::straightness(kModel, xi, line_samples(xi, points));
  CHECK(line.count == 21);
  CHECK(line.rms < 1e-12);
  CHECK(line.max < 1e-12);
  CHECK(std::abs(line.direction.dot(d)) == Approx(1.0).epsilon(1e-12));
  CHECK((line.point - p0).norm() < 1e-12);
}

TEST_CASE("Poses on a circle arc have the straightness of its sagitta", "[validation]") {
  const Eigen::VectorXd xi = kModel.nominal().values();
  // Chord 2h = 400 mm along e1, sagitta s = 2 mm along e2: radius R = (h^2 + s^2) / (2 s).
  const double h = 0.2, sagitta = 0.002, R = (h * h + sagitta * sagitta) / (2 * sagitta);
  const double alpha = std::asin(h / R);
  const Eigen::Vector3d e1 = Eigen::Vector3d(1, 0.2, 0).normalized();
  const Eigen::Vector3d e2 = e1.cross(Eigen::Vector3d::UnitZ()).cross(e1).normalized();
  const Eigen::Vector3d apex(0.75, 0.0, -0.6), centre = apex - R * e2;
  const int n = 41;
  std::vector<double> theta;
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < n; ++k) {
    theta.push_back(-alpha + 2 * alpha * k / (n - 1));
    points.push_back(centre + R * (std::sin(theta.back()) * e1 + std::cos(theta.back()) * e2));
  }
  // By symmetry the fitted line is parallel to the chord through the centroid: the
  // distances are R (cos theta_k - mean cos theta).
  double mean_cos = 0;
  for (double t : theta) mean_cos += std::cos(t) / n;
  double sum2 = 0, largest = 0;
  for (double t : theta) {
    const double d = R * (std::cos(t) - mean_cos);
    sum2 += d * d;
    largest = std::max(largest, std::abs(d));
  }
  const double rms = std::sqrt(sum2 / n);

  const auto arc = pmcal::straightness(kModel, xi, line_samples(xi, points));
  CHECK(arc.rms == Approx(rms).margin(1e-12));
  CHECK(arc.max == Approx(largest).margin(1e-12));
  CHECK(std::abs(arc.direction.dot(e1)) == Approx(1.0).epsilon(1e-12));
  // Near the parabola's continuous value, s * 2 / sqrt(45) (uniform along the chord).
  CHECK(arc.rms == Approx(sagitta * 2 / std::sqrt(45.0)).epsilon(0.05));
  // Direct fit of the board points instead: the same arc, shifted, the same figure.
  const auto board = pmcal::fit_line(points, "arc");
  CHECK(board.rms == Approx(rms).margin(1e-12));
}

TEST_CASE("Validation refuses sets too small to measure anything", "[validation]") {
  const Eigen::VectorXd xi = kModel.nominal().values();
  const Session s = validation_session(xi);
  using Catch::Contains;
  CHECK_THROWS_AS(pmcal::displacement_gaps(kModel, xi, s.samples, "identification"), pmcal::InputError);
  CHECK_THROWS_WITH(pmcal::displacement_gaps(kModel, xi, s.samples, "identification"),
                    Contains("pose set 'identification' has 1 sample(s) with a board pose"));
  CHECK_THROWS_WITH(pmcal::straightness(kModel, xi, s.samples),
                    Contains("pose set 'line' has 0 sample(s)") && Contains("at least 2"));
  CHECK_THROWS_WITH(pmcal::prediction_errors(kModel, xi, s.samples, X_CB().inverse(), "nope"),
                    Contains("pose set 'nope'"));
  const Eigen::Vector3d p(0.7, 0.1, -0.5);
  CHECK_THROWS_WITH(pmcal::straightness(kModel, xi, line_samples(xi, {p, p, p})),
                    Contains("pose set 'line'") && Contains("do not move"));
}

TEST_CASE("A sample the DKM cannot assemble is named", "[validation]") {
  const Eigen::VectorXd xi = kModel.nominal().values();
  Session s = validation_session(xi);
  s.samples[4].q << 1.0, -1.0, 0.0, 0.0;  // the legs of pair 1-2 would cross
  CHECK_THROWS_AS(pmcal::displacement_gaps(kModel, xi, s.samples, "validation"), pmcal::WorkspaceError);
  CHECK_THROWS_WITH(pmcal::displacement_gaps(kModel, xi, s.samples, "validation"),
                    Catch::Contains("image '" + s.samples[4].image + "' (set 'validation')"));
  s.samples[4].q = Eigen::Vector3d(1, 2, 3);
  CHECK_THROWS_WITH(pmcal::displacement_gaps(kModel, xi, s.samples, "validation"),
                    Catch::Contains("has 3 joint values, mechanism 'i4' has 4 actuators"));
}
