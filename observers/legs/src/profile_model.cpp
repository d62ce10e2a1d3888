#include "pmcal/observers/legs/profile_model.hpp"

#include <limits>

namespace pmcal::legs {

const DomeTable& DomeTable::get() {
  static const DomeTable table;
  return table;
}

DomeTable::DomeTable() {
  nu_ = static_cast<int>(std::ceil((1.0 + 6.5 * kKappaMax) / kStep)) + 2;
  table_.assign(static_cast<std::size_t>(kKappas) * nu_, 0.0f);
  constexpr int kHalf = static_cast<int>(1.0 / kStep);  // v samples at (m + 0.5) kStep, |v| < 1
  std::vector<double> dome(2 * kHalf), kernel;
  for (int m = 0; m < 2 * kHalf; ++m) {
    const double v = (m - kHalf + 0.5) * kStep;
    dome[m] = std::sqrt(std::max(0.0, 1.0 - v * v)) * kStep;
  }
  for (int k = 0; k < kKappas; ++k) {
    const double kappa = kKappaMin * std::exp(kLogRatio * k);
    // u_i - v_m = (i - m + kHalf - 0.5) kStep: the kernel at half-integer steps.
    const int reach = nu_ + 2 * kHalf;
    kernel.assign(static_cast<std::size_t>(2 * reach), 0.0);
    for (int d = -reach; d < reach; ++d) {
      const double x = (d - 0.5) * kStep / kappa;
      kernel[static_cast<std::size_t>(d + reach)] =
          std::exp(-0.5 * x * x) / (kappa * 2.5066282746310002);
    }
    for (int i = 0; i < nu_; ++i) {
      double sum = 0.0;
      for (int m = 0; m < 2 * kHalf; ++m)
        sum += dome[m] * kernel[static_cast<std::size_t>(i - m + kHalf + reach)];
      table_[static_cast<std::size_t>(k) * nu_ + i] = static_cast<float>(sum);
    }
  }
}

namespace {

/// log(h) of a slowly varying h (a rod's half-width over a chunk): exact at a
/// reference value, the series of log(1 + t) about it for |t| < 0.05 (error < 3e-13).
class SlowLog {
 public:
  double operator()(double h) {
    const double t = (h - ref_) * inv_ref_;
    if (!(std::abs(t) < 0.05)) {
      ref_ = h;
      inv_ref_ = 1.0 / h;
      log_ref_ = std::log(h);
      return log_ref_;
    }
    constexpr double c2 = 1.0 / 2, c3 = 1.0 / 3, c4 = 1.0 / 4, c5 = 1.0 / 5, c6 = 1.0 / 6,
                     c7 = 1.0 / 7, c8 = 1.0 / 8;
    return log_ref_ +
           t * (1 - t * (c2 - t * (c3 - t * (c4 - t * (c5 - t * (c6 - t * (c7 - t * c8)))))));
  }

 private:
  double ref_ = 0.0, inv_ref_ = std::numeric_limits<double>::quiet_NaN(), log_ref_ = 0.0;
};

/// Phi(z) given exp(-z^2 / 2) (Abramowitz and Stegun 7.1.26: |error| < 1.5e-7).
inline double normal_cdf(double z, double exp_half_z2) {
  const double t = 1.0 / (1.0 + 0.3275911 * M_SQRT1_2 * std::abs(z));
  const double tail =
      0.5 * exp_half_z2 *
      (t * (0.254829592 +
            t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429)))));
  return z >= 0.0 ? 1.0 - tail : tail;
}

}  // namespace

bool profile_basis(const FitPixel* px, const int* todo, int count, const Limbs& L, const Blur& blur,
                   BasisScratch& w, ProfileBasis* out) {
  constexpr double kInvSqrt2Pi = 0.3989422804014327;
  const double sigma = blur.sigma, f = L.f;
  for (std::vector<double>* v : {&w.e1, &w.e2, &w.h, &w.za, &w.zb, &w.ea, &w.eb})
    if (v->size() < static_cast<std::size_t>(count)) v->resize(static_cast<std::size_t>(count));
  double *e1 = w.e1.data(), *e2 = w.e2.data(), *h = w.h.data(), *za = w.za.data(),
         *zb = w.zb.data(), *ea = w.ea.data(), *eb = w.eb.data();
  // The limbs at e2 < e1 (px across), from the signed distances outward of each.
  bool ok = true;
  for (int j = 0; j < count; ++j) {
    const FitPixel& p = px[todo[j]];
    const double d1 = -f * (L.n1.x() * p.r1x + L.n1.y() * p.r1y - L.o1);
    const double d2 = -f * (L.n2.x() * p.r2x + L.n2.y() * p.r2y - L.o2);
    e1[j] = p.s - d1;
    e2[j] = p.s + d2;
    h[j] = 0.5 * (e1[j] - e2[j]);
    ok = ok && h[j] > 0.25 && !(sigma > DomeTable::kKappaMax * h[j]);
    za[j] = (e2[j] - p.s) * blur.inv;
    zb[j] = (e1[j] - p.s) * blur.inv;
  }
  if (!ok) return false;
  for (int j = 0; j < count; ++j) {
    ea[j] = std::exp(-0.5 * za[j] * za[j]);
    eb[j] = std::exp(-0.5 * zb[j] * zb[j]);
  }
  // The box 1 and t (P = 1, e; D = 0, 1).
  const double is2 = blur.inv * blur.inv;
  for (int j = 0; j < count; ++j) {
    const FitPixel& p = px[todo[j]];
    ProfileBasis& b = out[todo[j]];
    const double pa = kInvSqrt2Pi * ea[j], pb = kInvSqrt2Pi * eb[j];
    const double M0 = normal_cdf(zb[j], eb[j]) - normal_cdf(za[j], ea[j]);
    const double M1 = pa - pb;  // int z^k phi(z), z in [za, zb]
    b.v[0] = M0;
    b.v[1] = p.s * M0 + sigma * M1;
    b.v[3] = p.a * M0;
    const double g1 = pb * blur.inv, g2 = pa * blur.inv, d1 = p.s - e1[j], d2 = e2[j] - p.s;
    b.d_e1[0] = g1;
    b.d_e2[0] = -g2;
    b.d_sigma[0] = sigma * (d1 * is2 * g1 + d2 * is2 * g2);
    b.d_e1[1] = e1[j] * g1;
    b.d_e2[1] = -e2[j] * g2;
    b.d_sigma[1] = sigma * ((e1[j] * d1 * is2 - 1.0) * g1 + (e2[j] * d2 * is2 + 1.0) * g2);
  }
  // The dome, kappa = sigma / h (at least kKappaMin): where in the table, then the table.
  SlowLog log_h;
  double *u = za, *kappa = zb, *inv_kappa = ea, *log_ratio = eb;  // no longer needed
  for (int j = 0; j < count; ++j) {
    const FitPixel& p = px[todo[j]];
    const double centre = 0.5 * (e1[j] + e2[j]);
    const double inv_h = 1.0 / h[j], kappa_h = sigma * inv_h;
    u[j] = (p.s - centre) * inv_h;
    const bool floored = !(kappa_h >= DomeTable::kKappaMin);
    kappa[j] = floored ? DomeTable::kKappaMin : kappa_h;
    inv_kappa[j] = floored ? 1.0 / DomeTable::kKappaMin : h[j] * blur.inv;
    log_ratio[j] = floored ? 0.0 : std::max(blur.log_ratio - log_h(h[j]), 0.0);
  }
  for (int j = 0; j < count; ++j) {
    ProfileBasis& b = out[todo[j]];
    double dome, dome_u, dome_kappa;
    blur.dome.eval(u[j], log_ratio[j], inv_kappa[j], dome, dome_u, dome_kappa);
    b.v[2] = h[j] * dome;
    const double d_centre = -dome_u, d_h = dome - u[j] * dome_u - kappa[j] * dome_kappa;
    b.d_e1[2] = 0.5 * (d_centre + d_h);
    b.d_e2[2] = 0.5 * (d_centre - d_h);
    b.d_sigma[2] = dome_kappa;
  }
  return true;
}

}  // namespace pmcal::legs
