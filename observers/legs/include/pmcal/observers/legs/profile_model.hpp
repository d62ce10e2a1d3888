// The profile model: a rod's image across its axis, two blurred limb edges with the
// shading of a matte cylinder between them, and its basis functions and derivatives
// at the strip's pixels (the terms of the profile fit, profile_fit.hpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace pmcal::legs {

/// The Lambertian term of a cylinder's image, sqrt(1 - v^2) for v in [-1, 1] across
/// it (v = sin of the surface normal's angle from the view), blurred by a Gaussian of
/// sd kappa (in half-widths): D(u, kappa) = int sqrt(1 - v^2) phi_kappa(u - v) dv,
/// tabulated once (u >= 0: D is even in u), bilinear in u and log(kappa).
class DomeTable {
 public:
  static const DomeTable& get();  ///< the table, built on first use
  static constexpr double kKappaMin = 0.02, kKappaMax = 2.0;
  /// D and its derivatives in u and kappa; kappa in [kKappaMin, kKappaMax], given with
  /// log(kappa / kKappaMin) and 1 / kappa (the caller has them cheaper than a log each).
  void eval(double u, double log_ratio, double inv_kappa, double& D, double& D_u,
            double& D_kappa) const {
    const double sign = u < 0 ? -1.0 : 1.0, a = std::abs(u) * kInvStep;
    const double l = std::clamp(log_ratio * kInvLogRatio, 0.0, kKappas - 1.001);
    const int i = static_cast<int>(a), k = static_cast<int>(l);
    if (i + 1 >= nu_) {
      D = D_u = D_kappa = 0.0;
      return;
    }
    const double fu = a - i, fk = l - k;
    const float* r0 = &table_[static_cast<std::size_t>(k) * nu_ + i];
    const float* r1 = r0 + nu_;
    const double v0 = r0[0] + fu * (r0[1] - r0[0]), v1 = r1[0] + fu * (r1[1] - r1[0]);
    D = v0 + fk * (v1 - v0);
    D_u = sign * ((1 - fk) * (r0[1] - r0[0]) + fk * (r1[1] - r1[0])) * kInvStep;
    D_kappa = (v1 - v0) * kInvLogRatio * inv_kappa;
  }

 private:
  static constexpr double kStep = 0.01;  ///< in u and in v
  static constexpr double kInvStep = 1.0 / kStep;
  static constexpr int kKappas = 96;
  static constexpr double kLogRatio = 0.04847547;  ///< log(kKappaMax / kKappaMin) / (kKappas - 1)
  static constexpr double kInvLogRatio = 1.0 / kLogRatio;
  DomeTable();
  int nu_ = 0;
  std::vector<float> table_;
};

/// The rod's image across its axis. With s a pixel's coordinate across the rod and a
/// along it (px), the limbs at e2 < e1, centre c and half-width h: I = b0 + b1 s + b2 a
/// + the rod's shading less the background, (q0 + q3 a) + q1 t + q2 h sqrt(1 - ((t - c)
/// / h)^2) for t in [e2, e1] (ambient, and Lambertian under any distant lights: the
/// image of a matte cylinder; q3 a slow change of brightness along it, which a taper
/// would otherwise absorb), blurred by the Gaussian of sd sigma of the optics and the
/// pixel area. Linear in (b0, b1, b2, q0, q1, q2, q3) (basis values 1, s, a, then `v`:
/// box, box t, dome, box a); `d_e1`, `d_e2`, `d_sigma` are the derivatives of the first
/// three q-terms (box terms in closed form, by the heat equation d g / d sigma = sigma
/// d^2 g / d s^2; the dome from DomeTable), the fourth's being a times the first's.
struct ProfileBasis {
  double v[4];
  double d_e1[3], d_e2[3], d_sigma[3];
};

/// What the pixels of one evaluation share: the blur sigma (px), 1 / sigma,
/// log(sigma / kKappaMin) and the dome's table.
struct Blur {
  explicit Blur(double sigma_px)
      : sigma(sigma_px),
        inv(1.0 / sigma_px),
        log_ratio(std::log(sigma_px / DomeTable::kKappaMin)),
        dome(DomeTable::get()) {}
  double sigma, inv, log_ratio;
  const DomeTable& dome;
};

/// A pixel of the strip as the profile fit reads it: its position from each limb's
/// centre (normalised), across and along coordinates (px), grey level.
struct FitPixel {
  double r1x, r1y, r2x, r2y;
  double s, a, grey;
  int index;  ///< in the strip
};

/// The limb lines of one evaluation: normals, offsets (normalised); `f` px per unit.
struct Limbs {
  Eigen::Vector2d n1, n2;
  double o1 = 0.0, o2 = 0.0, f = 0.0;
};

/// Per-pixel intermediate values of profile_basis().
struct BasisScratch {
  std::vector<double> e1, e2, h, za, zb, ea, eb;
};

/// The basis of the pixels px[todo[j]], j < count, into out[todo[j]]; false if the rod is
/// too blurred for the model at one of them (sigma > 2 half-widths). In stages over the
/// pixels, each loop short enough for the processor to overlap the pixels' latencies.
bool profile_basis(const FitPixel* px, const int* todo, int count, const Limbs& L, const Blur& blur,
                   BasisScratch& w, ProfileBasis* out);

}  // namespace pmcal::legs
