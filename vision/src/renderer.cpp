// The synthetic camera (renderer.hpp): every pixel sample is a ray through the exact
// lens model (CameraModel::normalised), cast against the rods and the board.
#include "pmcal/vision/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>

#include "pmcal/core/error.hpp"
#include "renderer_internal.hpp"

namespace pmcal {

namespace {

using namespace render_detail;

// Shading (grey levels of 255). A headlight at the camera centre: Lambertian plus
// ambient, so that a rod is brightest on its axis and still well above the
// background at its limbs (the limb edges keep their contrast).
constexpr double kRodAlbedo = 235.0;
constexpr double kRodAmbient = 0.7;
constexpr double kBoardBlack = 18.0;
constexpr double kBoardWhite = 235.0;
constexpr double kBoardAmbient = 0.6;
constexpr double kBoardBack = 95.0;
constexpr double kBackgroundAmplitude = 6.0;  // peak deviation of the background texture

struct Hit {
  double t = kInf;  ///< ray parameter: the point is t * d
  double value = 0.0;
};

double shade(double albedo, double ambient, const Eigen::Vector3d& n, const Eigen::Vector3d& d) {
  return albedo * (ambient + (1.0 - ambient) * std::abs(n.dot(d)) / d.norm());
}

/// A smooth low-contrast background: a few long-wavelength plane waves, drawn from the seed.
struct Background {
  struct Wave {
    double kx, ky, phase, amplitude;
  };
  std::vector<Wave> waves;
  double mean = 0.0;

  Background(double mean_level, std::uint64_t seed) : mean(mean_level) {
    std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
    const auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    double total = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double wavelength = 150.0 + 450.0 * uniform(), angle = 2.0 * M_PI * uniform();
      const double w = 2.0 * M_PI / wavelength;
      waves.push_back(
          {w * std::cos(angle), w * std::sin(angle), 2.0 * M_PI * uniform(), 0.5 + uniform()});
      total += waves.back().amplitude;
    }
    for (Wave& wave : waves) wave.amplitude *= kBackgroundAmplitude / total;
  }

  /// One image row, by rotating phasors (no trigonometry per pixel).
  void row(int y, int width, float* out) const {
    for (int x = 0; x < width; ++x) out[x] = static_cast<float>(mean);
    for (const Wave& w : waves) {
      std::complex<double> z = std::polar(1.0, w.ky * y + w.phase);
      const std::complex<double> step = std::polar(1.0, w.kx);
      for (int x = 0; x < width; ++x, z *= step)
        out[x] += static_cast<float>(w.amplitude * z.imag());
    }
  }
};

/// Limb planes of a cylinder of length L seen from C (eq. 6): the two planes through C
/// tangent to it, unit normals ordered so that h1 x h2 is along +u (eq. 7). NaN when C
/// lies on the extension of the rod (within r of its axis line): seen end-on, the rod
/// has no limb lines.
void limb_planes(const Eigen::Vector3d& A, const Eigen::Vector3d& u, double L, double r,
                 Eigen::Vector3d& h1, Eigen::Vector3d& h2) {
  const Eigen::Vector3d p0 = A - A.dot(u) * u;  // axis point nearest C
  const double d0 = p0.norm();
  const double along = -A.dot(u);  // where p0 lies on the axis, from A
  PMCAL_THROW_UNLESS(d0 > r || along < 0 || along > L, InputError,
                     "the camera centre is inside a rod ({} m from its axis, radius {} m)", d0, r);
  if (d0 <= r) {
    h1 = h2 = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const Eigen::Vector3d e1 = p0 / d0, e2 = u.cross(e1);
  const double a = r / d0, b = std::sqrt(1.0 - a * a);
  // h . p0 = r for both; (a e1 - b e2) x (a e1 + b e2) = 2 a b (e1 x e2) = 2 a b u.
  h1 = a * e1 - b * e2;
  h2 = a * e1 + b * e2;
}

void check(const CameraModel& camera, const RenderOptions& options) {
  PMCAL_THROW_UNLESS(camera.width > 0 && camera.height > 0, InputError,
                     "render: camera image size {} x {} is not positive", camera.width,
                     camera.height);
  PMCAL_THROW_UNLESS(options.supersampling >= 1 && options.supersampling <= 16, InputError,
                     "render: supersampling {} is not in [1, 16]", options.supersampling);
  PMCAL_THROW_UNLESS(std::isfinite(options.blur_sigma_px) && options.blur_sigma_px >= 0.0,
                     InputError, "render: blur_sigma_px {} is not >= 0", options.blur_sigma_px);
  PMCAL_THROW_UNLESS(std::isfinite(options.noise_sd) && options.noise_sd >= 0.0, InputError,
                     "render: noise_sd {} is not >= 0", options.noise_sd);
  PMCAL_THROW_UNLESS(options.background >= 0 && options.background <= 255, InputError,
                     "render: background {} is not in [0, 255]", options.background);
}

/// Ground truth of the board: the pixel of each corner at out.X_CT (NaN behind the camera).
void board_truth(const CameraModel& camera, const BoardSpec& board, Rendering& out) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Eigen::Vector3d& p_T : board.corners()) {
    const Eigen::Vector3d p_C = out.X_CT * p_T;
    const std::optional<Eigen::Vector2d> px = camera.project(p_C);
    out.corner_pixels.push_back(px ? *px : Eigen::Vector2d(nan, nan));
  }
}

/// The image of the cylinders (out.rods in the same order) and the board at out.X_CT over
/// the background, then optics and sensor; also sets out.rods' visible fractions.
void draw(const CameraModel& camera, const BoardSpec& board, const std::vector<Cylinder>& cylinders,
          const RenderOptions& options, Rendering& out) {
  // The board, when drawn.
  std::optional<Plate> plate;
  cv::Mat texture;
  double texture_ppm = 0.0;
  if (options.draw_board) {
    Plate p;
    p.R = out.X_CT.linear();
    p.t = out.X_CT.translation();
    p.lo = board.top_left_T();
    p.hi = p.lo + board.size();
    p.facing = p.R.col(2).dot(p.t) > 0.0;  // C is on the -z_T side
    plate = p;
  }

  // Where each object can be seen, row by row; the board's texture resolution from its
  // nearest point (a texel no bigger than a pixel sample there).
  const double f = std::max(camera.K(0, 0), camera.K(1, 1));
  const double lens_margin = camera.distortion.size() > 0 ? 1.5 : 1.2;
  std::vector<Footprint> footprints;
  for (const Cylinder& c : cylinders) {
    std::vector<Eigen::Vector3d> axis;
    double z_min = kInf;
    constexpr int kAxisPoints = 64;
    for (int k = 0; k <= kAxisPoints; ++k) {
      axis.push_back(c.A + (c.L * k / kAxisPoints) * c.u);
      z_min = std::min(z_min, axis.back().z() - c.r);
    }
    Footprint fp(camera.height);
    if (z_min <= kMinDepth)
      fp.everywhere(camera.width);
    else
      fp.add_polyline(camera, axis, lens_margin * f * c.r / z_min + 3.0);
    footprints.push_back(std::move(fp));
  }
  std::optional<Footprint> plate_footprint;
  if (plate) {
    std::vector<Eigen::Vector3d> outline;
    const Eigen::Vector2d corners[4] = {
        plate->lo, {plate->hi.x(), plate->lo.y()}, plate->hi, {plate->lo.x(), plate->hi.y()}};
    double z_min = kInf;
    for (int e = 0; e < 4; ++e)
      for (int k = 0; k < 16; ++k) {
        const Eigen::Vector2d q = corners[e] + (corners[(e + 1) % 4] - corners[e]) * (k / 16.0);
        outline.push_back(plate->R * Eigen::Vector3d(q.x(), q.y(), 0.0) + plate->t);
        z_min = std::min(z_min, outline.back().z());
      }
    outline.push_back(outline.front());
    Footprint fp(camera.height);
    if (z_min <= kMinDepth) {
      fp.everywhere(camera.width);
    } else {
      // The outline's box in every row it spans: the board is convex.
      fp.add_polyline(camera, outline, 2.0);
      int y0 = camera.height, y1 = -1, x0 = camera.width, x1 = -1;
      for (int y = 0; y < camera.height; ++y)
        if (fp.lo[y] <= fp.hi[y]) {
          y0 = std::min(y0, y), y1 = std::max(y1, y);
          x0 = std::min(x0, fp.lo[y]), x1 = std::max(x1, fp.hi[y]);
        }
      for (int y = y0; y <= y1; ++y) fp.lo[y] = x0, fp.hi[y] = x1;
    }
    plate_footprint = std::move(fp);
    if (plate->facing) {
      const double square = board.square;
      const double longest = board.size().maxCoeff();
      double ppm = f * options.supersampling / std::max(z_min, 0.05);
      ppm = std::clamp(ppm, 500.0, 4096.0 / longest);
      ppm = std::max(1.0, std::ceil(square * ppm)) / square;  // whole texels per square
      texture_ppm = ppm;
      texture = board_image(board, ppm);
      PMCAL_THROW_UNLESS(texture.type() == CV_8UC1 && !texture.empty(), InputError,
                         "render: board image of '{}' is not an 8-bit grey image", board.text());
    }
  }

  // Cast the rays, row by row in parallel.
  const Background background(options.background, options.seed);
  cv::Mat image(camera.height, camera.width, CV_32FC1);
  const int ss = options.supersampling;
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& range) {
    std::vector<int> candidates;
    for (int y = range.start; y < range.end; ++y) {
      float* row = image.ptr<float>(y);
      background.row(y, camera.width, row);
      for (int x = 0; x < camera.width; ++x) {
        candidates.clear();
        for (std::size_t k = 0; k < footprints.size(); ++k)
          if (x >= footprints[k].lo[y] && x <= footprints[k].hi[y])
            candidates.push_back(static_cast<int>(k));
        const bool board_here =
            plate_footprint && x >= plate_footprint->lo[y] && x <= plate_footprint->hi[y];
        if (candidates.empty() && !board_here) continue;
        double sum = 0.0;
        for (int j = 0; j < ss; ++j)
          for (int i = 0; i < ss; ++i) {
            const Eigen::Vector3d d =
                ray(camera, x - 0.5 + (i + 0.5) / ss, y - 0.5 + (j + 0.5) / ss);
            Hit hit;
            hit.value = row[x];
            for (const int k : candidates) {
              Eigen::Vector3d n;
              const double t = intersect(cylinders[k], d, &n);
              if (t < hit.t) hit = {t, shade(kRodAlbedo, kRodAmbient, n, d)};
            }
            if (board_here) {
              Eigen::Vector2d p_T;
              const double t = intersect(*plate, d, &p_T);
              if (t < hit.t) {
                const Eigen::Vector3d n = plate->R.col(2);
                if (plate->facing) {
                  const double texel =
                      bilinear(texture, (p_T.x() - plate->lo.x()) * texture_ppm - 0.5,
                               (p_T.y() - plate->lo.y()) * texture_ppm - 0.5) /
                      255.0;
                  hit = {t, shade(kBoardBlack + texel * (kBoardWhite - kBoardBlack), kBoardAmbient,
                                  n, d)};
                } else {
                  hit = {t, shade(kBoardBack, kBoardAmbient, n, d)};
                }
              }
            }
            sum += hit.value;
          }
        row[x] = static_cast<float>(sum / (ss * ss));
      }
    }
  });

  // Visible fraction of each rod axis: samples inside the image whose ray from C meets
  // no other rod and not the board before it.
  for (std::size_t k = 0; k < cylinders.size(); ++k)
    out.rods[k].visible_fraction = visible_fraction(camera, cylinders[k], [&](const Eigen::Vector3d& p) {
      for (std::size_t j = 0; j < cylinders.size(); ++j)
        if (j != k && intersect(cylinders[j], p, nullptr) < 1.0) return true;
      return plate && intersect(*plate, p, nullptr) < 1.0;
    });

  // Optics and sensor: blur, then noise, then 8-bit.
  if (options.blur_sigma_px > 0.0)
    cv::GaussianBlur(image, image, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  if (options.noise_sd > 0.0) {
    cv::Mat noise(image.size(), CV_32FC1);
    cv::RNG rng(options.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options.noise_sd);
    image += noise;
  }
  image.convertTo(out.image, CV_8UC1);  // rounds and saturates to [0, 255]
}

}  // namespace

Rendering render(const Scene& scene, const RenderOptions& options) {
  PMCAL_THROW_UNLESS(scene.model != nullptr, InputError, "render: no mechanism model");
  check(scene.camera, options);
  const Eigen::VectorXd X = scene.model->dkm(scene.xi, scene.q);  // WorkspaceError outside
  const std::vector<Rod> rods = scene.model->legs(scene.xi, X);
  const Eigen::Isometry3d& X_CB = scene.setup.X_CB;

  Rendering out;
  out.X_CT = X_CB * scene.model->end_effector(scene.xi, X) * scene.setup.X_ET;
  board_truth(scene.camera, scene.board, out);
  std::vector<Cylinder> cylinders;
  for (std::size_t k = 0; k < rods.size(); ++k) {
    RodTruth t;
    t.rod = static_cast<int>(k);
    t.A_C = X_CB * rods[k].A;
    t.B_C = X_CB * rods[k].B;
    t.radius = rods[k].radius;
    const double L = (t.B_C - t.A_C).norm();
    PMCAL_THROW_UNLESS(L > 0.0 && t.radius > 0.0, InputError,
                       "render: rod {} has length {} m and radius {} m", k, L, t.radius);
    t.u_C = (t.B_C - t.A_C) / L;
    t.m_C = t.A_C.cross(t.u_C);
    limb_planes(t.A_C, t.u_C, L, t.radius, t.h1_C, t.h2_C);
    out.rods.push_back(t);
    cylinders.push_back({t.A_C, t.u_C, L, t.radius});
  }
  if (options.realism == Realism::kPlain) {
    draw(scene.camera, scene.board, cylinders, options, out);
  } else {
    const Eigen::Isometry3d X_CE = X_CB * scene.model->end_effector(scene.xi, X);
    draw_realistic(scene.camera, scene.board, cylinders,
                   place_bodies(options.bodies, X_CB, X_CE, out.rods),
                   X_CB.linear() * Eigen::Vector3d::UnitZ(), options, out);
  }
  return out;
}

Rendering render_board(const CameraModel& camera, const BoardSpec& board,
                       const Eigen::Isometry3d& X_CT, const RenderOptions& options) {
  check(camera, options);
  Rendering out;
  out.X_CT = X_CT;
  board_truth(camera, board, out);
  if (options.realism == Realism::kPlain)
    draw(camera, board, {}, options, out);
  else  // lit from above the image and behind the camera
    draw_realistic(camera, board, {}, {}, Eigen::Vector3d(0.0, -1.0, -1.0).normalized(), options,
                   out);
  return out;
}

}  // namespace pmcal
