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
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "pmcal/error.hpp"
#include "pmcal/observer.hpp"
#include "pmcal/so3.hpp"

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
  /// D and its derivatives in u and kappa; kappa in [kKappaMin, kKappaMax].
  void eval(double u, double kappa, double& D, double& D_u, double& D_kappa) const {
    const double sign = u < 0 ? -1.0 : 1.0, a = std::abs(u) / kStep;
    const double l = std::clamp(std::log(kappa / kKappaMin) / kLogRatio, 0.0, kKappas - 1.001);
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
    D_u = sign * ((1 - fk) * (r0[1] - r0[0]) + fk * (r1[1] - r1[0])) / kStep;
    D_kappa = (v1 - v0) / (kLogRatio * kappa);
  }

 private:
  static constexpr double kStep = 0.01;  ///< in u and in v
  static constexpr int kKappas = 96;
  static constexpr double kLogRatio = 0.04847547;  ///< log(kKappaMax / kKappaMin) / (kKappas - 1)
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
/// pixel area. Linear in (b0, b1, b2, q0, q1, q2, q3) (basis values `v`, in the order
/// 1, s, a, box, box t, dome, box a); `d_e1`, `d_e2`, `d_sigma` are the derivatives of
/// the four q-terms (box terms in closed form, by the heat equation
/// d g / d sigma = sigma d^2 g / d s^2; the dome from DomeTable).
/// False if the rod is too blurred for the model (sigma > 2 half-widths).
struct ProfileBasis {
  double v[7];
  double d_e1[4], d_e2[4], d_sigma[4];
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

bool profile_basis(double s, double a, double e1, double e2, double sigma, ProfileBasis& b) {
  constexpr double kInvSqrt2Pi = 0.3989422804014327;
  const double h = 0.5 * (e1 - e2), centre = 0.5 * (e1 + e2);
  if (!(h > 0.25) || sigma > DomeTable::kKappaMax * h) return false;
  const double za = (e2 - s) / sigma, zb = (e1 - s) / sigma;
  const double ea = std::exp(-0.5 * za * za), eb = std::exp(-0.5 * zb * zb);
  const double pa = kInvSqrt2Pi * ea, pb = kInvSqrt2Pi * eb;
  const double M0 = normal_cdf(zb, eb) - normal_cdf(za, ea);
  const double M1 = pa - pb;  // int z^k phi(z), z in [za, zb]
  b.v[0] = 1.0;
  b.v[1] = s;
  b.v[2] = a;
  b.v[3] = M0;
  b.v[4] = s * M0 + sigma * M1;
  b.v[6] = a * M0;
  const double g1 = pb / sigma, g2 = pa / sigma, d1 = s - e1, d2 = e2 - s;
  const double is2 = 1.0 / (sigma * sigma);
  const double P1[2] = {1.0, e1}, P2[2] = {1.0, e2}, D[2] = {0.0, 1.0};
  for (int k = 0; k < 2; ++k) {
    b.d_e1[k] = P1[k] * g1;
    b.d_e2[k] = -P2[k] * g2;
    b.d_sigma[k] = sigma * ((P1[k] * d1 * is2 - D[k]) * g1 + (P2[k] * d2 * is2 + D[k]) * g2);
  }
  const double u = (s - centre) / h, kappa = std::max(sigma / h, DomeTable::kKappaMin);
  double dome, dome_u, dome_kappa;
  DomeTable::get().eval(u, kappa, dome, dome_u, dome_kappa);
  b.v[5] = h * dome;
  const double d_centre = -dome_u, d_h = dome - u * dome_u - kappa * dome_kappa;
  b.d_e1[2] = 0.5 * (d_centre + d_h);
  b.d_e2[2] = 0.5 * (d_centre - d_h);
  b.d_sigma[2] = dome_kappa;
  b.d_e1[3] = a * b.d_e1[0];
  b.d_e2[3] = a * b.d_e2[0];
  b.d_sigma[3] = a * b.d_sigma[0];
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
  const LineFit* lines[2] = {&l1, &l2};
  const auto n_of = [&](int j, double angle) -> Eigen::Vector2d {
    return Eigen::Rotation2Dd(angle) * lines[j]->n;
  };
  struct State {
    Vec5 g;  ///< offset_1, angle_1, offset_2, angle_2 (normalised, rad), sigma (px)
    double cost = 0.0;
    Mat5 S;  ///< Schur complement of the geometric block
    Vec5 rhs;
    bool ok = false;
  };
  std::vector<ProfileBasis> basis(pixels.size());
  std::vector<double> residual(pixels.size(), 0.0);
  std::vector<double> d_x1(pixels.size()), d_x2(pixels.size());
  std::vector<Mat7> A_ll(static_cast<std::size_t>(chunks));
  std::vector<Eigen::Matrix<double, 7, 5>> A_lg(A_ll.size());
  std::vector<Vec7> b_l(A_ll.size()), c(A_ll.size());
  std::vector<int> count(A_ll.size());
  const auto evaluate = [&](const Vec5& g, std::size_t stride) {
    State st;
    st.g = g;
    const double sigma = g[4];
    if (!(sigma > 0.15 && sigma < 6.0)) return st;
    const Eigen::Vector2d n1 = n_of(0, g[1]), n2 = n_of(1, g[3]);
    for (int k = 0; k < chunks; ++k) {
      A_ll[k].setZero();
      A_lg[k].setZero();
      b_l[k].setZero();
      count[k] = 0;
    }
    for (std::size_t i = 0; i < pixels.size(); i += stride) {
      const StripPixel& p = pixels[i];
      // Signed distances (px) outward of each limb, and the limbs' across coordinates.
      const Eigen::Vector2d r1 = p.x - l1.centre, r2 = p.x - l2.centre;
      const double d1 = -f * (n1.dot(r1) - g[0]), d2 = -f * (n2.dot(r2) - g[2]);
      if (!profile_basis(p.s, p.a, p.s - d1, p.s + d2, sigma, basis[i])) return st;
      d_x1[i] = -f * Eigen::Vector2d(-n1.y(), n1.x()).dot(r1);  // d d1 / d angle_1
      d_x2[i] = -f * Eigen::Vector2d(-n2.y(), n2.x()).dot(r2);
      const Eigen::Map<const Vec7> v(basis[i].v);
      A_ll[p.chunk].noalias() += v * v.transpose();
      b_l[p.chunk] += p.grey * v;
      ++count[p.chunk];
    }
    for (int k = 0; k < chunks; ++k) {
      if (count[k] == 0) {
        c[k].setZero();
        continue;
      }
      c[k] = A_ll[k].ldlt().solve(b_l[k]);
      if (!c[k].allFinite()) return st;
    }
    Mat5 A_gg = Mat5::Zero();
    st.rhs.setZero();
    for (std::size_t i = 0; i < pixels.size(); i += stride) {
      const StripPixel& p = pixels[i];
      const ProfileBasis& b = basis[i];
      const Vec7& ck = c[p.chunk];
      const Eigen::Map<const Vec7> v(b.v);
      const double r = p.grey - v.dot(ck);
      residual[i] = r;
      st.cost += r * r;
      double dI_e1 = 0, dI_e2 = 0, dI_s = 0;
      for (int k = 0; k < 4; ++k) {
        dI_e1 += ck[3 + k] * b.d_e1[k];
        dI_e2 += ck[3 + k] * b.d_e2[k];
        dI_s += ck[3 + k] * b.d_sigma[k];
      }
      // e1 = s - d1, e2 = s + d2; d d_j / d offset_j = f.
      const double dI_d1 = -dI_e1, dI_d2 = dI_e2;
      Vec5 J;
      J << dI_d1 * f, dI_d1 * d_x1[i], dI_d2 * f, dI_d2 * d_x2[i], dI_s;
      A_gg.noalias() += J * J.transpose();
      st.rhs += r * J;
      A_lg[p.chunk] += v * J.transpose();
    }
    st.S = A_gg;
    for (int k = 0; k < chunks; ++k)
      if (count[k] > 0) st.S -= A_lg[k].transpose() * A_ll[k].ldlt().solve(A_lg[k]);
    st.ok = st.S.allFinite() && std::isfinite(st.cost);
    return st;
  };

  // Converged when no limb end moves by more than `tol` px; first on every 4th pixel.
  double reach = 0.0;  // normalised, from limb 1's centre to the farthest pixel
  for (const StripPixel& p : pixels) reach = std::max(reach, (p.x - l1.centre).norm());
  Vec5 g;
  g << 0.0, 0.0, 0.0, 0.0, sigma0;
  State best;
  for (const std::size_t stride : {4, 1}) {
    const double tol = stride > 1 ? 3e-3 : 1e-3;
    best = evaluate(g, stride);
    if (!best.ok) return std::nullopt;
    double lambda = 1e-3;
    for (int iteration = 0; iteration < (stride > 1 ? 10 : 1); ++iteration) {
      Mat5 A = best.S;
      A.diagonal() *= 1.0 + lambda;
      const Vec5 step = A.ldlt().solve(best.rhs);
      if (!step.allFinite()) return std::nullopt;
      const bool small = (std::abs(step[0]) + std::abs(step[1]) * reach) * f < tol &&
                         (std::abs(step[2]) + std::abs(step[3]) * reach) * f < tol &&
                         std::abs(step[4]) < tol;
      if (small) break;
      const State next = evaluate(best.g + step, stride);
      if (next.ok && next.cost <= best.cost) {
        best = next;
        lambda = std::max(lambda * 0.1, 1e-6);
      } else {
        lambda *= 10.0;
        if (lambda > 1e4) break;
      }
    }
    g = best.g;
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
  fit.residual = std::move(residual);  // of the last evaluation, on every pixel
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
          edges[j].push_back(c.camera.normalised(edge));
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
          for (int y = y0; y <= y1; ++y) {
            const uchar* row = grey.ptr<uchar>(y);
            for (int x = x0; x <= x1; ++x) {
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
              strip.push_back(px);
            }
          }
        }
        // Chunks with too few pixels are left out; the others numbered from 0.
        std::vector<int> chunk_id(chunk_count.size(), -1);
        int chunks = 0;
        for (std::size_t k = 0; k < chunk_count.size(); ++k)
          if (chunk_count[k] >= kMinChunkPixels) chunk_id[k] = chunks++;
        std::erase_if(strip, [&](const StripPixel& px) {
          return chunk_id[static_cast<std::size_t>(px.chunk)] < 0;
        });
        std::vector<double> chunk_along(static_cast<std::size_t>(chunks), 0.0);
        for (StripPixel& px : strip) {
          px.chunk = chunk_id[static_cast<std::size_t>(px.chunk)];
          chunk_along[static_cast<std::size_t>(px.chunk)] += px.a;
        }
        std::vector<int> in_chunk(static_cast<std::size_t>(chunks), 0);
        for (const StripPixel& px : strip) ++in_chunk[static_cast<std::size_t>(px.chunk)];
        for (StripPixel& px : strip)
          px.a -= chunk_along[static_cast<std::size_t>(px.chunk)] /
                  in_chunk[static_cast<std::size_t>(px.chunk)];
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
