// The profile fit on synthetic strips of a vertical rod whose image is computed by direct
// numerical integration (a matte cylinder's shading, a Gaussian blur): the limbs found
// where they are, their bias well under their spread, the spread growing with the noise
// and matching the reported covariance; its refusals; the dome table against quadrature.
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "pmcal/observers/legs/profile_fit.hpp"
#include "pmcal/observers/legs/profile_model.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal::legs;

namespace {

constexpr double kF = 1000.0;  // px per normalised unit

/// The rod: limbs at x = centre -+ half (px), background b, the rod's ambient q0 and
/// Lambertian q2 (grey levels), blurred by sigma px.
struct Rod1d {
  double centre = 20.0, half = 3.0;
  double b = 60.0, q0 = 40.0, q2 = 60.0, sigma = 0.6;
  bool step_only = false;  ///< one edge: the background steps up at the right limb
};

/// The blurred profile at x by quadrature: int I(t) phi_sigma(x - t) dt, I the sharp one.
double profile(const Rod1d& r, double x) {
  const int n = 4000;
  const double from = x - 8 * r.sigma, to = x + 8 * r.sigma, dt = (to - from) / n;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double t = from + (i + 0.5) * dt;
    double sharp = r.b;
    if (r.step_only) {
      if (t > r.centre + r.half) sharp += r.q0;
    } else if (std::abs(t - r.centre) < r.half) {
      const double v = (t - r.centre) / r.half;
      sharp += r.q0 + r.q2 * std::sqrt(1 - v * v);
    }
    const double z = (x - t) / r.sigma;
    sum += sharp * std::exp(-0.5 * z * z) / (r.sigma * std::sqrt(2 * M_PI)) * dt;
  }
  return sum;
}

/// The first lines: limb 1 (right, normal pointing into the rod, -x) at x1, limb 2 (left,
/// normal +x) at x2, px; vertical, centred at row 23.5.
void lines_at(double x1, double x2, LineFit& l1, LineFit& l2) {
  l1.n = Eigen::Vector2d(-1, 0);
  l1.centre = Eigen::Vector2d(x1 / kF, 23.5 / kF);
  l1.rho = l1.n.dot(l1.centre);
  l2.n = Eigen::Vector2d(1, 0);
  l2.centre = Eigen::Vector2d(x2 / kF, 23.5 / kF);
  l2.rho = l2.n.dot(l2.centre);
}

/// 48 rows (12 stations of 4 px, one chunk), 5 px of background beyond the first lines.
std::vector<StripPixel> strip_of(const Rod1d& rod, const LineFit& l1, const LineFit& l2,
                                 double noise, std::mt19937& rng, double saturate = 1e9) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<double> column;
  const double x1 = l1.centre.x() * kF, x2 = l2.centre.x() * kF;
  // Rows of an odd length: the fit's first stage takes every 4th pixel, which for rows of
  // a multiple of 4 would be every 4th column only (a rod at an angle to the pixel grid,
  // as in images, mixes them).
  const int from = static_cast<int>(std::floor(x2 - 5));
  int to = static_cast<int>(std::ceil(x1 + 5));
  if ((to - from + 1) % 2 == 0) ++to;
  for (int x = from; x <= to; ++x) column.push_back(profile(rod, x));
  std::vector<StripPixel> strip;
  for (int y = 0; y < 48; ++y)
    for (int x = from; x <= to; ++x) {
      StripPixel p;
      p.x = Eigen::Vector2d(x / kF, y / kF);
      const double d1 = -kF * (l1.n.dot(p.x) - l1.rho), d2 = -kF * (l2.n.dot(p.x) - l2.rho);
      p.s = 0.5 * (d1 - d2);
      p.a = y - 23.5;
      p.station = y / 4;
      p.chunk = 0;
      p.grey = std::min(saturate, column[static_cast<std::size_t>(x - from)] + noise * gauss(rng));
      strip.push_back(p);
    }
  return strip;
}

/// Where a fitted vertical line crosses row 23.5, px.
double x_of(const LineFit& l) { return (l.rho - l.n.y() * 23.5 / kF) / l.n.x() * kF; }

/// Mean error (bias), its sd (spread) and the mean reported sd, per limb, px.
struct Spread {
  double bias[2], sd[2], reported_sd[2];
  int fitted = 0;
};

Spread monte_carlo(const Rod1d& rod, double noise, int trials, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<double> errors[2];
  double rep[2] = {};
  Spread out{};
  for (int k = 0; k < trials; ++k) {
    LineFit l1, l2;  // started 0.15 px inward, as gradient-peak lines are
    lines_at(rod.centre + rod.half - 0.15, rod.centre - rod.half + 0.15, l1, l2);
    const auto fit = fit_profile(strip_of(rod, l1, l2, noise, rng), 1, l1, l2, kF, 0.8);
    if (!fit) continue;
    ++out.fitted;
    errors[0].push_back(x_of(fit->limb[0]) - (rod.centre + rod.half));
    errors[1].push_back(x_of(fit->limb[1]) - (rod.centre - rod.half));
    for (int j = 0; j < 2; ++j) rep[j] += std::sqrt(fit->cov(2 * j, 2 * j)) * kF;
  }
  for (int j = 0; j < 2; ++j) {
    double sum = 0.0, sum2 = 0.0;
    for (const double e : errors[j]) {
      sum += e;
      sum2 += e * e;
    }
    out.bias[j] = sum / out.fitted;
    out.sd[j] = std::sqrt(sum2 / out.fitted - out.bias[j] * out.bias[j]);
    out.reported_sd[j] = rep[j] / out.fitted;
  }
  return out;
}

}  // namespace

TEST_CASE("dome table: the blurred half-disc and its derivatives against quadrature") {
  const DomeTable& table = DomeTable::get();
  // D(u, kappa) = int_{-1}^{1} sqrt(1 - v^2) phi_kappa(u - v) dv, by the midpoint rule.
  const auto quadrature = [](double u, double kappa) {
    double D = 0.0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const double v = -1 + (i + 0.5) * 2.0 / n, z = (u - v) / kappa;
      D += std::sqrt(1 - v * v) * std::exp(-0.5 * z * z) / (kappa * std::sqrt(2 * M_PI)) * 2.0 / n;
    }
    return D;
  };
  for (const double kappa : {0.05, 0.2, 0.5, 1.0, 1.8})
    for (const double u : {0.0, 0.3, -0.7, 0.95, 1.4, -2.0}) {
      double d, d_u, d_kappa;
      table.eval(u, std::log(kappa / DomeTable::kKappaMin), 1.0 / kappa, d, d_u, d_kappa);
      INFO("u " << u << ", kappa " << kappa);
      CHECK(d == Approx(quadrature(u, kappa)).margin(2e-3));
      // The table is bilinear over cells of 0.01 in u: its slopes to a few %.
      const double h = 1e-4;
      CHECK(d_u == Approx((quadrature(u + h, kappa) - quadrature(u - h, kappa)) / (2 * h))
                       .epsilon(0.03)
                       .margin(0.02));
      CHECK(d_kappa ==
            Approx((quadrature(u, kappa + h) - quadrature(u, kappa - h)) / (2 * h)).epsilon(0.03).margin(0.02));
    }
}

TEST_CASE("profile fit: noise-free, the limbs where they are, the blur found") {
  std::mt19937 rng(1);
  for (const double sigma : {0.5, 0.6, 0.9})
    for (const double half : {2.5, 4.0})
      for (const double centre : {20.0, 20.25, 20.4}) {
      Rod1d rod;
      rod.sigma = sigma;
      rod.half = half;
      rod.centre = centre;
      LineFit l1, l2;
      lines_at(rod.centre + rod.half - 0.3, rod.centre - rod.half + 0.2, l1, l2);
      const auto fit = fit_profile(strip_of(rod, l1, l2, 0.0, rng), 1, l1, l2, kF, 0.8);
      INFO("sigma " << sigma << ", half-width " << half << ", centre " << centre);
      REQUIRE(fit);
      CHECK(x_of(fit->limb[0]) == Approx(rod.centre + rod.half).margin(0.02));
      CHECK(x_of(fit->limb[1]) == Approx(rod.centre - rod.half).margin(0.02));
      CHECK(fit->sigma_px == Approx(sigma).margin(0.05));
      CHECK(fit->rms < 0.05);  // grey levels: the model is the image
    }
}

TEST_CASE("profile fit: bias well under the spread, spread in proportion to the noise") {
  Rod1d rod;
  rod.centre = 20.3;
  // Noise of 0.5 and 1.5 grey levels on a contrast of 40 to 100: the linear regime. (At 4
  // grey levels the spread grows faster than the noise, 5.3 times that at 1: blur and
  // width trade off, and a few trials end at another blur.)
  const Spread at1 = monte_carlo(rod, 0.5, 100, 5);
  const Spread at3 = monte_carlo(rod, 1.5, 100, 6);
  REQUIRE(at1.fitted >= 98);
  REQUIRE(at3.fitted >= 98);
  for (int j = 0; j < 2; ++j) {
    INFO("limb " << j << ": noise 0.5: bias " << at1.bias[j] << " sd " << at1.sd[j] << " reported "
                 << at1.reported_sd[j] << "; noise 1.5: bias " << at3.bias[j] << " sd "
                 << at3.sd[j] << " reported " << at3.reported_sd[j]);
    CHECK(std::abs(at1.bias[j]) < 0.35 * at1.sd[j]);
    CHECK(std::abs(at3.bias[j]) < 0.35 * at3.sd[j]);
    CHECK(at3.sd[j] / at1.sd[j] == Approx(3.0).epsilon(0.3));
    // The reported sd (residual variance x inverse Schur complement) is the spread's.
    CHECK(at1.reported_sd[j] / at1.sd[j] == Approx(1.0).epsilon(0.3));
    CHECK(at3.reported_sd[j] / at3.sd[j] == Approx(1.0).epsilon(0.3));
  }
}

TEST_CASE("profile fit: refuses a flat strip, a single edge, and a saturated rod") {
  std::mt19937 rng(2);
  LineFit l1, l2;
  Rod1d rod;
  lines_at(rod.centre + rod.half, rod.centre - rod.half, l1, l2);
  Rod1d flat = rod;
  flat.q0 = flat.q2 = 0.0;
  CHECK_FALSE(fit_profile(strip_of(flat, l1, l2, 1.0, rng), 1, l1, l2, kF, 0.8));
  Rod1d step = rod;
  step.step_only = true;
  step.q0 = 100;
  CHECK_FALSE(fit_profile(strip_of(step, l1, l2, 1.0, rng), 1, l1, l2, kF, 0.8));
  Rod1d bright = rod;
  bright.q0 = 200;
  CHECK_FALSE(fit_profile(strip_of(bright, l1, l2, 1.0, rng, 255.0), 1, l1, l2, kF, 0.8));
}
