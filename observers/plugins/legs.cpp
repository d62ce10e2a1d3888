// The legs observer: each rod's axis line from the two limb edges of its cylinder
// image (eq. 6-7 of Renaud et al. 2004). The rods are predicted from the nominal
// geometry and the approximate camera pose; edges are searched along the normals
// of the predicted limb lines, fitted robustly as lines in normalised coordinates,
// then refined together by fitting a model of the whole rod profile (two blurred
// limb edges with shading between them) to every pixel of the rod's strip, and
// turned into the axis direction u (eq. 7) and, with the rod radius, its moment.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "pmcal/core/error.hpp"
#include "pmcal/vision/observer.hpp"
#include "pmcal/core/so3.hpp"

namespace {

using pmcal::ObserverReport;

constexpr double kMinDepth = 0.05;        ///< m: parts nearer the camera plane are not searched
constexpr double kSearchPx = 6.0;         ///< half-window of the edge search along the normal, px
constexpr double kEndMargin = 0.08;       ///< of the rod length, skipped at each end (joints)
constexpr double kSampleSpacingPx = 4.0;  ///< between edge samples along a limb
constexpr int kMinEdgePoints = 8;         ///< per limb, after outlier rejection
constexpr double kMinContrast = 4.0;      ///< grey levels per px, smallest accepted edge gradient
constexpr double kMinSpanPx = 20.0;       ///< the inliers of a limb must span this much
/// Floors (px) for what residuals cannot show, edge-localisation bias: on the line offset
/// of the gradient-peak edges (used when the profile fit fails), and at each end of each
/// limb of the profile fit (measured: 0.01-0.02 px at blur <= 0.7 px, docs/observers.md).
constexpr double kEdgeBiasPx = 0.15;
constexpr double kProfileBiasPx = 0.02;
/// Bias (px) of the two limbs moving apart together, on top: the range's (bench_vision_accuracy).
constexpr double kWidthBiasPx = 0.04;
constexpr double kStripMarginPx = 5.0;  ///< of background beyond each limb in the profile fit
/// A limb with a non-parallel rod nearer than this (px, predicted) is not searched; with one
/// nearer than 2 kSearchPx, its outward search stops halfway to it. The profile strip stops
/// halfway to any rod beside it, parallel or not.
constexpr double kMinClearPx = 1.5;
/// The range of the measured axis (from the apparent width and the known radius) may
/// differ from the predicted one by this fraction; more, and the two limbs found are not
/// this rod's (typically one belongs to a rod beside it in the image).
constexpr double kMaxRangeError = 0.1;
constexpr double kParallelCos = 1.0 - 1e-9;  ///< |cos| of the angle between parallel rods
constexpr int kStationsPerChunk = 12;   ///< stations (48 px) sharing photometric parameters
constexpr int kMinChunkPixels = 60;

/// Limb planes of a cylinder seen from C (eq. 6): unit normals h1, h2 with
/// h_j . p = r for the axis points p, and h1 x h2 along u.
void limb_planes(const Eigen::Vector3d& A, const Eigen::Vector3d& u, double r, Eigen::Vector3d& h1,
                 Eigen::Vector3d& h2) {
  const Eigen::Vector3d p0 = A - A.dot(u) * u;
  const double d0 = p0.norm();
  const Eigen::Vector3d e1 = p0 / d0, e2 = u.cross(e1);
  const double a = r / d0, b = std::sqrt(1.0 - a * a);
  h1 = a * e1 - b * e2;
  h2 = a * e1 + b * e2;
}

float grey_at(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = img.ptr<uchar>(y0);
  const uchar* r1 = img.ptr<uchar>(y0 + 1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
                            fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

/// A line n . x = rho in normalised coordinates (n unit), fitted to points.
struct LineFit {
  Eigen::Vector2d n, centre;
  double rho = 0.0;
  double var_offset = 0.0;  ///< of the line's normal offset at `centre`
  double var_angle = 0.0;   ///< of its angle
  std::vector<Eigen::Vector2d> inliers;
  double span = 0.0;  ///< extent of the inliers along the line
};

/// Weighted total least squares.
void tls(const std::vector<Eigen::Vector2d>& x, const std::vector<double>& w, Eigen::Vector2d& n,
         Eigen::Vector2d& centre) {
  double sw = 0.0;
  centre.setZero();
  for (std::size_t i = 0; i < x.size(); ++i) {
    centre += w[i] * x[i];
    sw += w[i];
  }
  centre /= sw;
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (std::size_t i = 0; i < x.size(); ++i)
    S += w[i] * (x[i] - centre) * (x[i] - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(S);
  const Eigen::Vector2d m = eig.eigenvectors().col(0);
  n = m.dot(n) < 0 ? Eigen::Vector2d(-m) : m;
}

/// Robust fit (Huber IRLS, then 3-sigma inliers) of edge points near the predicted
/// line (n0, rho0); `px` is pixels per normalised unit.
std::optional<LineFit> fit_line(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d n,
                                double rho, double gate, double px) {
  std::vector<Eigen::Vector2d> x;
  for (const auto& p : points)
    if (std::abs(n.dot(p) - rho) < gate) x.push_back(p);
  if (static_cast<int>(x.size()) < kMinEdgePoints) return std::nullopt;
  std::vector<double> w(x.size(), 1.0), r(x.size());
  Eigen::Vector2d centre;
  double scale = gate;
  for (int iteration = 0; iteration < 8; ++iteration) {
    tls(x, w, n, centre);
    rho = n.dot(centre);
    for (std::size_t i = 0; i < x.size(); ++i) r[i] = n.dot(x[i]) - rho;
    std::vector<double> a(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) a[i] = std::abs(r[i]);
    std::nth_element(a.begin(), a.begin() + static_cast<long>(a.size() / 2), a.end());
    scale = std::max(1.4826 * a[a.size() / 2], 0.02 / px);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double k = 1.345 * scale;
      w[i] = std::abs(r[i]) <= k ? 1.0 : k / std::abs(r[i]);
    }
  }
  LineFit fit;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::abs(r[i]) < 3.0 * scale) fit.inliers.push_back(x[i]);
  const auto count = static_cast<int>(fit.inliers.size());
  if (count < kMinEdgePoints) return std::nullopt;
  fit.n = n;
  tls(fit.inliers, std::vector<double>(fit.inliers.size(), 1.0), fit.n, fit.centre);
  fit.rho = fit.n.dot(fit.centre);
  const Eigen::Vector2d along(-fit.n.y(), fit.n.x());
  double ss = 0.0, tt = 0.0, tmin = 1e300, tmax = -1e300;
  for (const auto& p : fit.inliers) {
    const double e = fit.n.dot(p) - fit.rho, t = along.dot(p - fit.centre);
    ss += e * e;
    tt += t * t;
    tmin = std::min(tmin, t);
    tmax = std::max(tmax, t);
  }
  const double s2 = std::max(ss / (count - 2), std::pow(0.02 / px, 2));
  fit.var_offset = s2 / count + std::pow(kEdgeBiasPx / px, 2);
  fit.var_angle = s2 / tt;
  fit.span = (tmax - tmin) * px;
  return fit;
}

/// The Lambertian term of a cylinder's image, sqrt(1 - v^2) for v in [-1, 1] across
/// it (v = sin of the surface normal's angle from the view), blurred by a Gaussian of
/// sd kappa (in half-widths): D(u, kappa) = int sqrt(1 - v^2) phi_kappa(u - v) dv,
/// tabulated once (u >= 0: D is even in u), bilinear in u and log(kappa).
class DomeTable {
 public:
  static const DomeTable& get() {
    static const DomeTable table;
    return table;
  }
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
  DomeTable() {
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

/// A pixel of a rod's strip: normalised position, across coordinate from the first
/// estimate of the rod's centre line (px, positive toward limb 1), grey level, chunk.
struct StripPixel {
  Eigen::Vector2d x;
  double s = 0.0;
  double a = 0.0;  ///< along the rod (px), from its chunk's mean
  int station = 0;
  double grey = 0.0;
  int chunk = 0;
};

/// The two limb lines refined by the profile fit.
struct ProfileFit {
  LineFit limb[2];
  Eigen::Matrix4d cov;  ///< of (offset, angle) of limb 1 then limb 2 (normalised units, rad)
  double sigma_px = 0.0, rms = 0.0;
  int pixels = 0;
  std::vector<double> residual;  ///< grey levels, per pixel
};

/// Gauss-Newton / Levenberg-Marquardt on the limb lines (offset and angle of each
/// about its first estimate) and the blur, the photometric parameters of each chunk
/// eliminated (variable projection: solved exactly, then a Schur complement).
/// `f` is pixels per normalised unit.
std::optional<ProfileFit> fit_profile(const std::vector<StripPixel>& pixels, int chunks,
                                      const LineFit& l1, const LineFit& l2, double f,
                                      double sigma0) {
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  using Mat7 = Eigen::Matrix<double, 7, 7>;
  using Mat75 = Eigen::Matrix<double, 7, 5>;
  const LineFit* lines[2] = {&l1, &l2};
  const auto n_of = [&](int j, double angle) -> Eigen::Vector2d {
    return Eigen::Rotation2Dd(angle) * lines[j]->n;
  };
  // The pixels grouped by chunk, all of them and every 4th (the first stage), with the
  // sums of the basis terms that do not move with the fit (1, s, a).
  using Pixel = FitPixel;
  struct Set {
    std::vector<Pixel> px;
    std::vector<int> begin;  ///< of each chunk in px, and the end
    std::vector<Eigen::Matrix3d> A0;
    std::vector<Eigen::Vector3d> b0;
    std::vector<ProfileBasis> basis;  ///< of the last evaluation
  };
  // Per-pixel storage, kept from one call to the next (this thread's).
  struct Workspace {
    Set coarse, full;
    std::vector<int> order, from_coarse;
    std::vector<double> residual, moved, coarse_residual;
    std::vector<Vec5> jacobian, coarse_jacobian;
    std::vector<Mat75> K;
    std::vector<int> todo;
    BasisScratch scratch;
  };
  thread_local Workspace ws;
  const auto at_least = [](auto& v, std::size_t n) {
    if (v.size() < n) v.resize(n);
  };
  std::vector<int>& order = ws.order;
  order.resize(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) order[i] = static_cast<int>(i);
  const auto by_chunk = [&](int i, int j) { return pixels[i].chunk < pixels[j].chunk; };
  if (!std::is_sorted(order.begin(), order.end(), by_chunk))
    std::stable_sort(order.begin(), order.end(), by_chunk);
  const auto make_set = [&](Set& set, int stride) {
    set.px.clear();
    set.begin.assign(static_cast<std::size_t>(chunks) + 1, 0);
    set.A0.resize(static_cast<std::size_t>(chunks));
    set.b0.resize(static_cast<std::size_t>(chunks));
    for (const int i : order) {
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
        const Pixel& p = set.px[i];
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
  };
  Set &coarse = ws.coarse, &full = ws.full;
  make_set(coarse, 4);
  make_set(full, 1);
  const std::size_t n = full.px.size();
  // The full set's evaluation takes the coarse one's pixels from its last evaluation
  // when at the same point.
  std::vector<int>& from_coarse = ws.from_coarse;
  from_coarse.assign(n, -1);
  {
    std::vector<int>& where = ws.order;  // no longer needed as the order
    for (std::size_t i = 0; i < n; ++i) where[full.px[i].index] = static_cast<int>(i);
    for (std::size_t i = 0; i < coarse.px.size(); ++i)
      from_coarse[where[coarse.px[i].index]] = static_cast<int>(i);
  }
  bool coarse_done = false;  // coarse.basis holds all of coarse_g's
  Vec5 coarse_g;
  // Of the last evaluation on all pixels (in `full` order): residuals, the Jacobian
  // of the model in the geometric parameters, and per chunk A_ll^-1 A_lg.
  at_least(ws.residual, n);
  at_least(ws.moved, n);
  at_least(ws.jacobian, n);
  at_least(ws.coarse_residual, coarse.px.size());
  at_least(ws.coarse_jacobian, coarse.px.size());
  at_least(ws.K, static_cast<std::size_t>(chunks));
  double* residual = ws.residual.data();
  Vec5* jacobian = ws.jacobian.data();
  Mat75* K = ws.K.data();

  struct State {
    Vec5 g;  ///< offset_1, angle_1, offset_2, angle_2 (normalised, rad), sigma (px)
    double cost = 0.0;
    Mat5 S;  ///< Schur complement of the geometric block
    Vec5 rhs;
    bool ok = false;
    bool complete = false;  ///< every pixel evaluated
  };
  // On all pixels, the residuals go to `res_full`.
  const auto evaluate = [&](Set& set, const Vec5& g, double* res_full) {
    const bool keep = &set == &full, reuse = keep && coarse_done && coarse_g == g;
    double* res = keep ? res_full : ws.coarse_residual.data();
    Vec5* jac = keep ? jacobian : ws.coarse_jacobian.data();
    if (!keep) coarse_done = false;
    State st;
    st.g = g;
    if (!(g[4] > 0.15 && g[4] < 6.0)) return st;
    const Blur blur(g[4]);
    const Eigen::Vector2d n1 = n_of(0, g[1]), n2 = n_of(1, g[3]);
    Limbs limbs;
    limbs.n1 = n1;
    limbs.n2 = n2;
    limbs.o1 = g[0];
    limbs.o2 = g[2];
    limbs.f = f;
    double S[5][5] = {}, rhs[5] = {};
    for (int k = 0; k < chunks; ++k) {
      const int first = set.begin[k], end = set.begin[k + 1];
      if (first == end) {
        K[k].setZero();
        continue;
      }
      // The linear photometric parameters: A_ll c = b_l, the fixed terms' part known.
      std::vector<int>& todo = ws.todo;
      todo.clear();
      for (int i = first; i < end; ++i) {
        if (reuse && from_coarse[i] >= 0)
          set.basis[i] = coarse.basis[from_coarse[i]];
        else
          todo.push_back(i);
      }
      if (!profile_basis(set.px.data(), todo.data(), static_cast<int>(todo.size()), limbs, blur,
                         ws.scratch, set.basis.data()))
        return st;
      double A[4][7] = {}, b[4] = {};
      for (int i = first; i < end; ++i) {
        const Pixel& p = set.px[i];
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
      if (!c.allFinite()) return st;
      // Residuals and the Jacobian, then their sums (apart, as above).
      for (int i = first; i < end; ++i) {
        const Pixel& p = set.px[i];
        const ProfileBasis& bs = set.basis[i];
        const double r = p.grey - (c[0] + c[1] * p.s + c[2] * p.a + c[3] * bs.v[0] +
                                   c[4] * bs.v[1] + c[5] * bs.v[2] + c[6] * bs.v[3]);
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
        const Pixel& p = set.px[i];
        const ProfileBasis& bs = set.basis[i];
        const double r = res[i];
        const double* J = jac[i].data();
        st.cost += r * r;
        for (int q = 0; q < 5; ++q) {
          for (int j = 0; j <= q; ++j) S[q][j] += J[q] * J[j];
          rhs[q] += r * J[q];
        }
        const double v[7] = {1.0, p.s, p.a, bs.v[0], bs.v[1], bs.v[2], bs.v[3]};
        for (int m = 0; m < 7; ++m)
          for (int q = 0; q < 5; ++q) A_lg[m][q] += v[m] * J[q];
      }
      const Mat75 A_lg_k =
          Eigen::Map<const Eigen::Matrix<double, 7, 5, Eigen::RowMajor>>(&A_lg[0][0]);
      K[k] = ldlt.solve(A_lg_k);
      const Mat5 schur = A_lg_k.transpose() * K[k];
      for (int q = 0; q < 5; ++q)
        for (int j = 0; j <= q; ++j) S[q][j] -= schur(q, j);
    }
    for (int q = 0; q < 5; ++q) {
      for (int j = 0; j <= q; ++j) st.S(q, j) = st.S(j, q) = S[q][j];
      st.rhs[q] = rhs[q];
    }
    st.complete = true;
    st.ok = st.S.allFinite() && std::isfinite(st.cost);
    if (!keep) {
      coarse_done = true;
      coarse_g = g;
    }
    return st;
  };

  // Converged when no limb end moves by more than `tol` px; first on every 4th pixel.
  double reach = 0.0;  // normalised, from limb 1's centre to the farthest pixel
  for (const StripPixel& p : pixels) reach = std::max(reach, (p.x - l1.centre).norm());
  const auto small = [&](const Vec5& step, double tol) {
    return (std::abs(step[0]) + std::abs(step[1]) * reach) * f < tol &&
           (std::abs(step[2]) + std::abs(step[3]) * reach) * f < tol && std::abs(step[4]) < tol;
  };
  Vec5 g;
  g << 0.0, 0.0, 0.0, 0.0, sigma0;
  State best = evaluate(coarse, g, nullptr);
  if (!best.ok) return std::nullopt;
  double lambda = 1e-3;
  for (int iteration = 0; iteration < 10; ++iteration) {
    Mat5 A = best.S;
    A.diagonal() *= 1.0 + lambda;
    const Vec5 step = A.ldlt().solve(best.rhs);
    if (!step.allFinite()) return std::nullopt;
    if (small(step, 3e-3)) break;
    const State next = evaluate(coarse, best.g + step, nullptr);
    if (next.ok && next.cost <= best.cost) {
      best = next;
      lambda = std::max(lambda * 0.1, 1e-6);
    } else {
      lambda *= 10.0;
      if (lambda > 1e4) break;
    }
  }
  // Then one step on all pixels. The first stage has converged to 3e-3 px; a step that
  // moves no limb end by more than kLinearPx nor the blur by more than kLinearSigma is
  // one over which the model is linear: its cost and residuals are then the linearised
  // ones (variable projection: r - J_red step, J_red = J - V A_ll^-1 A_lg), and the Schur
  // complement (hence the covariance) the one at its start. A longer step is evaluated.
  constexpr double kLinearPx = 0.05, kLinearSigma = 0.01;
  best = evaluate(full, best.g, residual);
  if (!best.ok) return std::nullopt;
  {
    Mat5 A = best.S;
    A.diagonal() *= 1.0 + 1e-3;
    const Vec5 step = A.ldlt().solve(best.rhs);
    if (!step.allFinite()) return std::nullopt;
    const Vec5 g1 = best.g + step;
    if (small(step, 1e-3)) {
      // converged
    } else if (small(step, kLinearPx) && std::abs(step[4]) < kLinearSigma) {
      // The step is taken if the model holds at its end (as evaluate() requires).
      bool valid = g1[4] > 0.15 && g1[4] < 6.0;
      const Eigen::Vector2d n1 = n_of(0, g1[1]), n2 = n_of(1, g1[3]);
      double* moved = ws.moved.data();
      double cost = 0.0;
      for (int k = 0; k < chunks && valid; ++k) {
        const Vec7 Kd = K[k] * step;
        for (int i = full.begin[k]; i < full.begin[k + 1]; ++i) {
          const Pixel& p = full.px[i];
          const ProfileBasis& bs = full.basis[i];
          const double d1 = -f * (n1.x() * p.r1x + n1.y() * p.r1y - g1[0]);
          const double d2 = -f * (n2.x() * p.r2x + n2.y() * p.r2y - g1[2]);
          const double h = -0.5 * (d1 + d2);
          if (!(h > 0.25) || g1[4] > DomeTable::kKappaMax * h) {
            valid = false;
            break;
          }
          const double r = residual[i] - jacobian[i].dot(step) +
                           (Kd[0] + Kd[1] * p.s + Kd[2] * p.a + Kd[3] * bs.v[0] + Kd[4] * bs.v[1] +
                            Kd[5] * bs.v[2] + Kd[6] * bs.v[3]);
          moved[i] = r;
          cost += r * r;
        }
      }
      if (valid && std::isfinite(cost) && cost <= best.cost) {
        best.g = g1;
        best.cost = cost;
        std::swap(ws.residual, ws.moved);
        residual = ws.residual.data();
      }
    } else {
      // The residuals of the last complete evaluation, taken or not (for the stations).
      const State next = evaluate(full, g1, ws.moved.data());
      if (next.complete) {
        std::swap(ws.residual, ws.moved);
        residual = ws.residual.data();
      }
      if (next.ok && next.cost <= best.cost) best = next;
    }
  }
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
  for (std::size_t i = 0; i < n; ++i)
    fit.residual[static_cast<std::size_t>(full.px[i].index)] = residual[i];
  for (int j = 0; j < 2; ++j) {
    LineFit& l = fit.limb[j];
    l = *lines[j];
    l.n = n_of(j, best.g[2 * j + 1]);
    l.centre = lines[j]->centre + best.g[2 * j] * l.n;
    l.rho = l.n.dot(l.centre);
  }
  return fit;
}

/// Plane normal h of the line moved by (offset, angle) about its centre, signed as `sign_of`.
Eigen::Vector3d plane_of(const LineFit& f, double offset, double angle,
                         const Eigen::Vector3d& sign_of) {
  const Eigen::Vector2d n = Eigen::Rotation2Dd(angle) * f.n;
  const double rho = n.dot(f.centre + offset * f.n);
  Eigen::Vector3d h(n.x(), n.y(), -rho);
  h.normalize();
  return h.dot(sign_of) < 0 ? Eigen::Vector3d(-h) : h;
}

/// Axis direction (eq. 7) and the axis point nearest C from the two limb planes.
void axis_from_limbs(const Eigen::Vector3d& h1, const Eigen::Vector3d& h2, double r,
                     const Eigen::Vector3d& u_sign, Eigen::Vector3d& u, Eigen::Vector3d& p) {
  u = h1.cross(h2).normalized();
  if (u.dot(u_sign) < 0) u = -u;
  Eigen::Matrix3d M;
  M << h1.transpose(), h2.transpose(), u.transpose();
  p = M.partialPivLu().solve(Eigen::Vector3d(r, r, 0.0));
}

/// Distance from the ray t v (t > 0, v unit) to the segment A + s u, s in [0, L];
/// `t_hit` is the ray parameter of the nearest point.
double ray_segment_distance(const Eigen::Vector3d& v, const Eigen::Vector3d& A,
                            const Eigen::Vector3d& u, double L, double& t_hit) {
  const double b = v.dot(u), d = v.dot(A), e = u.dot(A);
  const double den = 1.0 - b * b;
  double s = den > 1e-12 ? (b * d - e) / den : 0.0;
  s = std::clamp(s, 0.0, L);
  const Eigen::Vector3d q = A + s * u;
  t_hit = std::max(0.0, v.dot(q));
  return (q - t_hit * v).norm();
}

/// Keeps only the direction of a rod whose edges are partly its parallel neighbour's. The
/// two limbs then belong to different cylinders, which the limb model does not know:
/// measured, their direction errors are twice the sd of a rod's own (chi-square 5 to 11 on
/// 2 degrees of freedom, test_observers), so the variance is taken 4 times larger.
void direction_only(pmcal::RodObservation& obs) {
  obs.m_C.reset();
  obs.covariance->bottomRows<3>().setZero();
  obs.covariance->rightCols<3>().setZero();
  *obs.covariance *= 4.0;
  obs.sigma_u *= 2.0;
}

struct PredictedRod {
  Eigen::Vector3d A, B, u;
  double L = 0.0, r = 0.0;
};

class LegsObserver final : public pmcal::Observer {
 public:
  std::string name() const override { return "legs"; }
  bool needs_setup() const override { return true; }
  pmcal::ObserverMeasures measures() const override { return {.rod_lines = true}; }

  ObserverReport observe(const pmcal::ObserverContext& c, const cv::Mat& grey,
                         pmcal::Sample& sample, cv::Mat* overlay) const override {
    pmcal::check_observer_image(c, grey, sample);
    PMCAL_THROW_UNLESS(c.model != nullptr && c.setup.has_value(), pmcal::InputError,
                       "image '{}': the legs observer needs the mechanism and the camera pose",
                       sample.image);
    ObserverReport report;
    Eigen::VectorXd X;
    try {
      X = c.model->dkm(c.xi, sample.q);
    } catch (const pmcal::Error& e) {
      report.missing.push_back(
          fmt::format("rods: no nominal pose for these joint values ({})", e.what()));
      return report;
    }
    const std::vector<pmcal::Rod> rods_B = c.model->legs(c.xi, X);
    std::vector<PredictedRod> rods;
    for (const auto& rod : rods_B) {
      PredictedRod p;
      p.A = c.setup->X_CB * rod.A;
      p.B = c.setup->X_CB * rod.B;
      p.L = (p.B - p.A).norm();
      p.u = (p.B - p.A) / p.L;
      p.r = rod.radius;
      rods.push_back(p);
    }
    // The board hides what is behind it and brings edges of its own: predicted
    // from the nominal model, or where the board observer found it.
    const Eigen::Isometry3d X_CT =
        sample.board ? sample.board->X_CT
                     : c.setup->X_CB * c.model->end_effector(c.xi, X) * c.setup->X_ET;
    const Eigen::Vector2d board_min = c.board.top_left_T(), board_max = board_min + c.board.size();
    const double f = 0.5 * (c.camera.K(0, 0) + c.camera.K(1, 1));
    const bool pinhole = c.camera.distortion.size() == 0 || c.camera.distortion.isZero(0.0);
    const Eigen::Matrix3d K_inv = c.camera.K.inverse();
    double sigma_guess = 0.8;  ///< px, blur of the profile fit's start
    // What each measured rod adds to the overlay, and whether it is brighter than the
    // background beside it: decided once all rods are measured (below).
    struct Measured {
      std::size_t index;  ///< in sample.rods
      bool brighter;
      bool beside_only_parallel;
      std::vector<Eigen::Vector2d> edge_pixels;
      std::optional<Eigen::Vector2d> axis_from, axis_to;
    };
    std::vector<Measured> measured;

    for (std::size_t k = 0; k < rods.size(); ++k) {
      const PredictedRod& rod = rods[k];
      const std::string what = fmt::format("rod {}", k);
      if (rod.A.z() < kMinDepth && rod.B.z() < kMinDepth) {
        report.missing.push_back(what + ": behind the camera");
        continue;
      }
      const Eigen::Vector3d p0 = rod.A - rod.A.dot(rod.u) * rod.u;
      if (p0.norm() < 2.0 * rod.r) {
        report.missing.push_back(what + ": seen end on");
        continue;
      }
      Eigen::Vector3d h_pred[2];
      limb_planes(rod.A, rod.u, rod.r, h_pred[0], h_pred[1]);
      const double t0 = std::max(kEndMargin * rod.L, 3.0 * rod.r), t1 = rod.L - t0;
      if (t1 <= t0) {
        report.missing.push_back(what + ": too short");
        continue;
      }
      const auto a = c.camera.project(rod.A + t0 * rod.u), b = c.camera.project(rod.A + t1 * rod.u);
      const double length_px = a && b ? (*a - *b).norm() : 400.0;
      const int samples = std::clamp(static_cast<int>(length_px / kSampleSpacingPx), 10, 120);

      int in_view = 0, unhidden = 0, total = 0;
      std::vector<char> usable(2 * static_cast<std::size_t>(samples), 0);  // per limb and station
      // Per limb and station: predicted clear distance (px) to the nearest other rod.
      std::vector<double> clear_px(2 * static_cast<std::size_t>(samples), 2 * kSearchPx);
      std::vector<Eigen::Vector2d> edges[2];                               // normalised
      std::vector<Eigen::Vector2d> edge_pixels;
      int brighter_inside = 0;  // edges with the rod side brighter, minus those darker
      // Whether every rod within reach of the edge search is parallel to this one (the
      // other rod of a parallelogram): any two of their limb planes then meet along u.
      bool beside_only_parallel = true;
      bool parallel_beside = false;  // a parallel rod within reach at some station
      for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < samples; ++i) {
          ++total;
          const double t = t0 + (t1 - t0) * (i + 0.5) / samples;
          const Eigen::Vector3d axis = rod.A + t * rod.u;
          const Eigen::Vector3d P = axis - rod.r * h_pred[j];  // on limb j: h_j . P = 0
          if (P.z() < kMinDepth) continue;
          const auto pixel = c.camera.project(P);
          const auto centre = c.camera.project(axis);
          const auto ahead = c.camera.project(P + 1e-3 * rod.u);
          if (!pixel || !centre || !ahead) continue;
          const double border = kSearchPx + 2.0;
          if (pixel->x() < border || pixel->y() < border ||
              pixel->x() > c.camera.width - 1 - border || pixel->y() > c.camera.height - 1 - border)
            continue;
          ++in_view;
          // Hidden: another rod within kMinClearPx of this limb's ray, or the board within
          // the search window. A rod nearer than the window limits the search below.
          const double depth = P.norm();
          const Eigen::Vector3d v = P / depth;
          const double margin = (kSearchPx + 1.0) * depth / f;
          // A parallel rod beside it does not hide it: whichever of their limbs is found, the
          // direction holds, and a wrong line position shows in the range (below).
          double clear = 2 * kSearchPx, clear_other = 2 * kSearchPx;  // all rods; non-parallel
          for (std::size_t m = 0; m < rods.size(); ++m) {
            if (m == k) continue;
            double t_hit = 0.0;
            const double gap = ray_segment_distance(v, rods[m].A, rods[m].u, rods[m].L, t_hit) -
                               rods[m].r;  // m, from the surface of rod m, at range t_hit
            const double gap_px = gap * f / std::max(t_hit, kMinDepth);
            clear = std::min(clear, gap_px);
            if (std::abs(rods[m].u.dot(rod.u)) < kParallelCos)
              clear_other = std::min(clear_other, gap_px);
          }
          if (clear_other < 2 * kSearchPx) beside_only_parallel = false;
          if (clear < kSearchPx + 2 && clear_other >= 2 * kSearchPx) parallel_beside = true;
          clear_px[static_cast<std::size_t>(j * samples + i)] = clear;
          bool hidden = clear_other < kMinClearPx;
          if (!hidden) {
            const Eigen::Vector3d v_T = X_CT.linear().transpose() * v,
                                  o_T = X_CT.inverse().translation();
            if (std::abs(v_T.z()) > 1e-9) {
              const double s = -o_T.z() / v_T.z();
              const Eigen::Vector3d hit = o_T + s * v_T;
              const double mt = margin * s / depth;
              hidden = s > 0 && hit.x() > board_min.x() - mt && hit.x() < board_max.x() + mt &&
                       hit.y() > board_min.y() - mt && hit.y() < board_max.y() + mt;
            }
          }
          if (hidden) continue;
          ++unhidden;
          usable[static_cast<std::size_t>(j * samples + i)] = 1;
          // Search along the image normal, outward, within the window (inward: at
          // most to 80 % of the apparent width, never to the other limb).
          Eigen::Vector2d tangent = (*ahead - *pixel).normalized();
          Eigen::Vector2d normal(-tangent.y(), tangent.x());
          if (normal.dot(*pixel - *centre) < 0) normal = -normal;
          const double half_width = (*pixel - *centre).norm();
          const int inward = std::max(
              2, std::min(static_cast<int>(kSearchPx), static_cast<int>(1.6 * half_width)));
          const int outward = static_cast<int>(std::min(kSearchPx, 0.5 * clear_other));
          float profile[64];
          const int count = inward + outward + 1;
          for (int s = 0; s < count; ++s) {
            const Eigen::Vector2d q = *pixel + (s - inward) * normal;
            profile[s] = grey_at(grey, q.x(), q.y());
          }
          int best = -1;
          float best_g = static_cast<float>(kMinContrast);
          for (int s = 1; s + 1 < count; ++s) {
            const float g = std::abs(profile[s + 1] - profile[s - 1]) * 0.5f;
            if (g > best_g) {
              best_g = g;
              best = s;
            }
          }
          if (best < 2 || best > count - 3) continue;  // at the window's border: not a peak
          const double gm = std::abs(profile[best] - profile[best - 2]) * 0.5;
          const double gp = std::abs(profile[best + 2] - profile[best]) * 0.5;
          const double den = gm - 2.0 * best_g + gp;
          const double offset = den < 0 ? 0.5 * (gm - gp) / den : 0.0;
          const Eigen::Vector2d edge = *pixel + (best - inward + offset) * normal;
          edges[j].push_back(pinhole ? Eigen::Vector2d((K_inv * edge.homogeneous()).hnormalized())
                                     : c.camera.normalised(edge));
          brighter_inside += profile[best - 1] > profile[best + 1] ? 1 : -1;
          edge_pixels.push_back(edge);
        }
      }
      const int needed = 2 * kMinEdgePoints;
      if (unhidden < needed) {
        report.missing.push_back(
            what + (total - in_view >= in_view - unhidden ? ": out of view" : ": hidden"));
        continue;
      }
      std::optional<LineFit> fits[2];
      for (int j = 0; j < 2; ++j) {
        const Eigen::Vector3d& h = h_pred[j];
        const double nn = h.head<2>().norm();
        fits[j] = fit_line(edges[j], h.head<2>() / nn, -h.z() / nn, (kSearchPx + 1.0) / f, f);
      }
      if (!fits[0] || !fits[1] || fits[0]->span < kMinSpanPx || fits[1]->span < kMinSpanPx) {
        report.missing.push_back(
            fmt::format("{}: too few edge points ({} and {} of {} searched)", what,
                        fits[0] ? fits[0]->inliers.size() : edges[0].size(),
                        fits[1] ? fits[1]->inliers.size() : edges[1].size(), total));
        continue;
      }
      // The profile fit over the strip between the two limbs, at the stations where
      // neither limb is hidden; the gradient-peak lines if it fails.
      Eigen::Matrix4d cov_lines = Eigen::Vector4d(fits[0]->var_offset, fits[0]->var_angle,
                                                  fits[1]->var_offset, fits[1]->var_angle)
                                      .asDiagonal();
      {
        const double spacing_px = length_px / samples;
        std::vector<StripPixel> strip;
        std::vector<int> chunk_count((samples + kStationsPerChunk - 1) / kStationsPerChunk, 0);
        std::vector<double> chunk_along(chunk_count.size(), 0.0);
        for (int i = 0; i < samples; ++i) {
          if (!usable[static_cast<std::size_t>(i)] ||
              !usable[static_cast<std::size_t>(samples + i)])
            continue;
          const Eigen::Vector3d axis = rod.A + (t0 + (t1 - t0) * (i + 0.5) / samples) * rod.u;
          Eigen::Vector2d e_px[2];
          bool ok = true;
          for (int j = 0; j < 2 && ok; ++j) {
            const Eigen::Vector3d P = axis - rod.r * h_pred[j];
            Eigen::Vector2d x = P.head<2>() / P.z();
            x -= (fits[j]->n.dot(x) - fits[j]->rho) * fits[j]->n;  // onto the fitted limb
            e_px[j] = c.camera.pixel(x);
            ok = e_px[j].allFinite();
          }
          if (!ok) continue;
          const Eigen::Vector2d centre = 0.5 * (e_px[0] + e_px[1]);
          const double width = (e_px[0] - e_px[1]).norm();
          if (!(width > 0.5)) continue;
          const Eigen::Vector2d across = (e_px[0] - e_px[1]) / width;
          const Eigen::Vector2d along(-across.y(), across.x());
          // Background beyond each limb, halfway to a rod beside it at most.
          const double beyond[2] = {
              std::min(kStripMarginPx, 0.5 * clear_px[static_cast<std::size_t>(i)]),
              std::min(kStripMarginPx, 0.5 * clear_px[static_cast<std::size_t>(samples + i)])};
          const double half = 0.5 * width + kStripMarginPx, band = 0.5 * spacing_px;
          const int x0 = std::max(0, static_cast<int>(std::floor(centre.x() - half - band)));
          const int x1 =
              std::min(c.camera.width - 1, static_cast<int>(std::ceil(centre.x() + half + band)));
          const int y0 = std::max(0, static_cast<int>(std::floor(centre.y() - half - band)));
          const int y1 =
              std::min(c.camera.height - 1, static_cast<int>(std::ceil(centre.y() + half + band)));
          const double lo = -0.5 * width - beyond[1], hi = 0.5 * width + beyond[0];
          for (int y = y0; y <= y1; ++y) {
            const uchar* row = grey.ptr<uchar>(y);
            // The columns where the band along and the span across meet this row (a pixel
            // wider: the test below decides).
            double from = x0, to = x1;
            const double dy = y - centre.y();
            const auto narrow = [&](double slope, double offset, double min, double max) {
              if (std::abs(slope) < 1e-6) return;
              double p = centre.x() + (min - offset) / slope,
                     q = centre.x() + (max - offset) / slope;
              if (p > q) std::swap(p, q);
              from = std::max(from, p - 1.0);
              to = std::min(to, q + 1.0);
            };
            narrow(along.x(), along.y() * dy, -band, band);
            narrow(across.x(), across.y() * dy, lo, hi);
            if (from > to) continue;
            const int xa = static_cast<int>(std::floor(from)), xb = static_cast<int>(std::ceil(to));
            for (int x = xa; x <= xb; ++x) {
              const Eigen::Vector2d d(x - centre.x(), y - centre.y());
              const double a = along.dot(d);
              const double c_across = across.dot(d);  // toward limb 0
              if (a < -band || a >= band || c_across > 0.5 * width + beyond[0] ||
                  c_across < -0.5 * width - beyond[1])
                continue;
              StripPixel px;
              px.x = pinhole ? Eigen::Vector2d(K_inv(0, 0) * x + K_inv(0, 1) * y + K_inv(0, 2),
                                               K_inv(1, 1) * y + K_inv(1, 2))
                             : c.camera.normalised(Eigen::Vector2d(x, y));
              const double d1 = -f * (fits[0]->n.dot(px.x) - fits[0]->rho);
              const double d2 = -f * (fits[1]->n.dot(px.x) - fits[1]->rho);
              px.s = 0.5 * (d1 - d2);
              px.a = i * spacing_px + a;
              px.grey = row[x];
              px.chunk = i / kStationsPerChunk;
              px.station = i;
              ++chunk_count[static_cast<std::size_t>(px.chunk)];
              chunk_along[static_cast<std::size_t>(px.chunk)] += px.a;
              strip.push_back(px);
            }
          }
        }
        // Chunks with too few pixels are left out; the others numbered from 0.
        std::vector<int> chunk_id(chunk_count.size(), -1);
        int chunks = 0;
        for (std::size_t k = 0; k < chunk_count.size(); ++k)
          if (chunk_count[k] >= kMinChunkPixels) chunk_id[k] = chunks++;
        // `a` from its chunk's mean.
        std::size_t kept = 0;
        for (const StripPixel& px : strip) {
          const auto k = static_cast<std::size_t>(px.chunk);
          if (chunk_id[k] < 0) continue;
          StripPixel& q = strip[kept++];
          q = px;
          q.a -= chunk_along[k] / chunk_count[k];
          q.chunk = chunk_id[k];
        }
        strip.resize(kept);
        std::optional<ProfileFit> profile =
            chunks > 0 ? fit_profile(strip, chunks, *fits[0], *fits[1], f, sigma_guess)
                       : std::nullopt;
        // Stations that the model does not explain (something else in the strip: a joint,
        // a shadow, an unpredicted occluder) are left out and the fit run again: those
        // whose mean square residual exceeds 3 times the median station's.
        if (profile) {
          std::vector<double> ss(static_cast<std::size_t>(samples), 0.0);
          std::vector<int> n(static_cast<std::size_t>(samples), 0);
          for (std::size_t i = 0; i < strip.size(); ++i) {
            ss[static_cast<std::size_t>(strip[i].station)] += std::pow(profile->residual[i], 2);
            ++n[static_cast<std::size_t>(strip[i].station)];
          }
          std::vector<double> ms;
          for (int i = 0; i < samples; ++i)
            if (n[static_cast<std::size_t>(i)] > 0)
              ms.push_back(ss[static_cast<std::size_t>(i)] / n[static_cast<std::size_t>(i)]);
          std::vector<double> sorted = ms;
          std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                           sorted.end());
          const double limit = 3.0 * sorted[sorted.size() / 2];
          const std::size_t before = strip.size();
          std::erase_if(strip, [&](const StripPixel& px) {
            const auto i = static_cast<std::size_t>(px.station);
            return ss[i] / n[i] > limit;
          });
          if (strip.size() < before) {
            std::vector<int> left(static_cast<std::size_t>(chunks), 0);
            for (const StripPixel& px : strip) ++left[static_cast<std::size_t>(px.chunk)];
            std::erase_if(strip, [&](const StripPixel& px) {
              return left[static_cast<std::size_t>(px.chunk)] < kMinChunkPixels;
            });
            profile = strip.empty()
                          ? std::nullopt
                          : fit_profile(strip, chunks, *fits[0], *fits[1], f, sigma_guess);
          }
        }
        if (profile) {
          sigma_guess = profile->sigma_px;  // the next rod's start: the optics are the same
          fits[0] = profile->limb[0];
          fits[1] = profile->limb[1];
          // Plus the model's bias floor, independent at the two ends of each limb (px):
          // b^2 / 2 on the offset at the centre, 2 b^2 / length^2 on the angle.
          int first = samples, last = -1;
          for (const StripPixel& px : strip) {
            first = std::min(first, px.station);
            last = std::max(last, px.station);
          }
          const double length = std::max(1.0, (last - first + 1) * spacing_px);  // px
          // Measured to grow with the blur (the limbs' light mixes): 0.02 px up to sigma 0.75 px,
          // as sigma^3 beyond. Most rods' errors are half that (bench_vision_accuracy: error / sd
          // 0.4 to 0.9), but with 0.01 px a few rods land 5 to 6 sd off (test_observers).
          const double b2 =
              std::pow(kProfileBiasPx * std::max(1.0, std::pow(profile->sigma_px / 0.75, 3)), 2);
          cov_lines = profile->cov;
          for (const int j : {0, 2}) {
            cov_lines(j, j) += 0.5 * b2 / (f * f);
            cov_lines(j + 1, j + 1) += 2.0 * b2 / (length * length);
          }
        }
      }
      // Eq. 7 and the axis point nearest C; covariance by numerical derivatives
      // with respect to each line's offset and angle about its centre.
      const auto solve = [&](const Eigen::Vector4d& d, Eigen::Vector3d& u, Eigen::Vector3d& p) {
        const Eigen::Vector3d h1 = plane_of(*fits[0], d[0], d[1], h_pred[0]);
        const Eigen::Vector3d h2 = plane_of(*fits[1], d[2], d[3], h_pred[1]);
        axis_from_limbs(h1, h2, rod.r, rod.u, u, p);
      };
      Eigen::Vector3d u, p;
      solve(Eigen::Vector4d::Zero(), u, p);
      Eigen::Matrix<double, 6, 4> J;
      for (int i = 0; i < 4; ++i) {
        const double step = 1e-3 * std::sqrt(cov_lines(i, i));
        Eigen::Vector4d d = Eigen::Vector4d::Zero();
        Eigen::Vector3d up, pp, um, pm;
        d[i] = step;
        solve(d, up, pp);
        d[i] = -step;
        solve(d, um, pm);
        J.block<3, 1>(0, i) = (up - um) / (2 * step);
        J.block<3, 1>(3, i) = (pp - pm) / (2 * step);
      }
      // The apparent width, hence the range, has a bias of its own: the two limbs move
      // apart together when the blur or the shading is not the model's. Of the two
      // offset modes (o1 + o2, o1 - o2) the width is the one that moves p along itself.
      Eigen::Vector4d width_mode(1, 0, 1, 0), shift_mode(1, 0, -1, 0);
      if (std::abs(p.normalized().dot(J.bottomRows<3>() * shift_mode)) >
          std::abs(p.normalized().dot(J.bottomRows<3>() * width_mode)))
        std::swap(width_mode, shift_mode);
      cov_lines += std::pow(kWidthBiasPx / f, 2) * width_mode * width_mode.transpose();
      const Eigen::Matrix<double, 6, 6> cov = J * cov_lines * J.transpose();
      const double var_u = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov.topLeftCorner<3, 3>())
                               .eigenvalues()(2);
      const double var_p =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov.bottomRightCorner<3, 3>())
              .eigenvalues()(2);
      if (!u.allFinite() || !p.allFinite() || !std::isfinite(var_u + var_p) || p.z() <= 0) {
        report.missing.push_back(what + ": edges give no valid axis");
        continue;
      }
      if (std::acos(std::clamp(u.dot(rod.u), -1.0, 1.0)) > 0.2) {
        report.missing.push_back(what + ": edges disagree with the prediction");
        continue;
      }
      // The range from the apparent width is wrong when a limb found is a parallel rod's:
      // the direction is still right (eq. 7 holds for any two planes along u), not the line.
      // With a parallel rod within reach of the edge search, which edge is whose cannot be
      // told from one edge profile: the line is not trusted even when its range fits.
      const bool range_agrees = std::abs(p.norm() / p0.norm() - 1.0) <= kMaxRangeError;
      const bool line_measured = range_agrees && !parallel_beside;
      if (!line_measured && !beside_only_parallel) {
        report.missing.push_back(
            range_agrees
                ? fmt::format("{}: a parallel rod and another rod beside it: its edges are "
                              "ambiguous",
                              what)
                : fmt::format("{}: its apparent width puts it at {:.3g} m, the prediction at "
                              "{:.3g} m (an edge of something beside it?)",
                              what, p.norm(), p0.norm()));
        continue;
      }
      if (!line_measured)
        report.missing.push_back(fmt::format(
            "{}: line position (direction measured): a parallel rod beside it (apparent width: "
            "{:.3g} m away, predicted {:.3g} m)",
            what, p.norm(), p0.norm()));
      pmcal::RodObservation obs;
      obs.rod = static_cast<int>(k);
      obs.u_C = u;
      obs.m_C = p.cross(u);
      obs.sigma_u = std::max(std::sqrt(var_u), 1e-9);
      obs.sigma_m = std::max(std::sqrt(var_p), 1e-9);
      // Of (u, m), m = p x u: dm = [p]x du - [u]x dp.
      Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Zero();
      T.topLeftCorner<3, 3>().setIdentity();
      T.bottomLeftCorner<3, 3>() = pmcal::skew(p);
      T.bottomRightCorner<3, 3>() = -pmcal::skew(u);
      obs.covariance = T * cov * T.transpose();
      if (!line_measured) direction_only(obs);
      // The measured axis between the points nearest the predicted ends, for the overlay.
      const auto end_px = [&](const Eigen::Vector3d& E) {
        return c.camera.project(p + (E - p).dot(u) * u);
      };
      measured.push_back({sample.rods.size(), brighter_inside > 0, beside_only_parallel,
                          std::move(edge_pixels),
                          end_px(rod.A + t0 * rod.u), end_px(rod.A + t1 * rod.u)});
      sample.rods.push_back(obs);
    }
    // The rods share one contrast with the background, bright or dark. A rod measured with
    // the other, where most are not, is the gap between two rods side by side in the image:
    // its two edges are theirs.
    int brighter = 0;
    for (const Measured& m : measured) brighter += m.brighter ? 1 : -1;
    if (brighter != 0) {
      std::vector<pmcal::RodObservation> kept(sample.rods.begin(),
                                              sample.rods.begin() + static_cast<std::ptrdiff_t>(
                                                  measured.empty() ? sample.rods.size()
                                                                   : measured.front().index));
      std::vector<Measured> kept_measured;
      for (Measured& m : measured) {
        if (m.brighter == (brighter > 0)) {
          kept.push_back(sample.rods[m.index]);
          kept_measured.push_back(std::move(m));
        } else if (m.beside_only_parallel) {
          // The gap between this rod and its parallel neighbour: the direction holds.
          pmcal::RodObservation obs = sample.rods[m.index];
          if (obs.m_C) {
            direction_only(obs);
            report.missing.push_back(fmt::format(
                "rod {}: line position (direction measured): the edges found bound the gap "
                "between it and the parallel rod beside it",
                obs.rod));
          }
          kept.push_back(obs);
          kept_measured.push_back(std::move(m));
        } else {
          report.missing.push_back(fmt::format(
              "rod {}: {} than the background, unlike the other rods: the gap between two rods?",
              sample.rods[m.index].rod, m.brighter ? "brighter" : "darker"));
        }
      }
      sample.rods = std::move(kept);
      measured = std::move(kept_measured);
    }
    if (overlay != nullptr)
      for (const Measured& m : measured) {
        for (const auto& e : m.edge_pixels)
          cv::circle(*overlay, cv::Point2d(e.x(), e.y()), 1, cv::Scalar(0, 255, 255), -1);
        if (m.axis_from && m.axis_to)
          cv::line(*overlay, cv::Point2d(m.axis_from->x(), m.axis_from->y()),
                   cv::Point2d(m.axis_to->x(), m.axis_to->y()), cv::Scalar(255, 255, 0), 1,
                   cv::LINE_AA);
      }
    return report;
  }
};

}  // namespace

PMCAL_OBSERVER_PLUGIN(LegsObserver, "legs", "1.0.0",
                      "Rod axis lines from the two limb edges of each cylinder (eq. 6-7)")
