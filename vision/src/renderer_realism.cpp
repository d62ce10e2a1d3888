// The realism presets (renderer.hpp, docs/rendering.md): a directional light with
// ambient and cast shadows, metallic rods (Blinn-Phong highlights, sides darkening away
// from the light), painted bodies, a glossy board, over a cluttered background.
#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <random>

#include "pmcal/core/error.hpp"
#include "renderer_internal.hpp"

namespace pmcal {

Realism parse_realism(const std::string& name) {
  if (name == "plain") return Realism::kPlain;
  if (name == "lab") return Realism::kLab;
  if (name == "workshop") return Realism::kWorkshop;
  throw InputError(fmt::format("realism '{}' is not one of plain, lab, workshop", name));
}

const char* realism_name(Realism realism) {
  switch (realism) {
    case Realism::kPlain:
      return "plain";
    case Realism::kLab:
      return "lab";
    case Realism::kWorkshop:
      return "workshop";
  }
  return "?";
}

namespace render_detail {

namespace {

constexpr double kFar = 4.0;          // m: depth given to the background (defocus)
constexpr double kShadowBias = 1e-5;  // m: shadow rays start this far off the surface

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

/// Nearest t > 0 of the ray o + t d with the body, and the outward normal there.
double intersect(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                 Eigen::Vector3d* normal) {
  const Eigen::Matrix3d& R = s.X_CS.linear();
  if (s.shape == Body::Shape::kCylinder) {
    const Eigen::Vector3d u = R.col(2);
    const Cylinder c{s.X_CS.translation() - s.half.z() * u - o, u, 2.0 * s.half.z(), s.half.x()};
    return render_detail::intersect(c, d, normal);
  }
  // Slabs, in S.
  const Eigen::Vector3d oS = R.transpose() * (o - s.X_CS.translation()), dS = R.transpose() * d;
  double t0 = -kInf, t1 = kInf;
  int axis = -1;
  double sign = 0.0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dS[a]) < 1e-15) {
      if (std::abs(oS[a]) > s.half[a]) return kInf;
      continue;
    }
    double ta = (-s.half[a] - oS[a]) / dS[a], tb = (s.half[a] - oS[a]) / dS[a];
    double sa = -1.0;
    if (ta > tb) std::swap(ta, tb), sa = 1.0;
    if (ta > t0) t0 = ta, axis = a, sign = sa;
    t1 = std::min(t1, tb);
    if (t0 > t1) return kInf;
  }
  if (t0 <= 0.0 || axis < 0) return kInf;  // from inside: treated as no hit
  if (normal) *normal = sign * R.col(axis);
  return t0;
}

/// Ray o + t d against the rod and the board (origin shifted to o).
double intersect(const Cylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                 Eigen::Vector3d* normal) {
  return render_detail::intersect(Cylinder{c.A - o, c.u, c.L, c.r}, d, normal);
}
double intersect(const Plate& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                 Eigen::Vector2d* p_T) {
  Plate q = p;
  q.t = p.t - o;
  return render_detail::intersect(q, d, p_T);
}

/// Bounding sphere test: can the ray o + t d (t in (0, t_max)) come within `radius` of c?
bool near(const Eigen::Vector3d& c, double radius, const Eigen::Vector3d& o,
          const Eigen::Vector3d& d, double t_max) {
  const Eigen::Vector3d oc = c - o;
  const double t = std::clamp(oc.dot(d) / d.squaredNorm(), 0.0, t_max);
  return (oc - t * d).squaredNorm() <= radius * radius;
}

/// Everything that can hide a point or cast a shadow.
struct World {
  const std::vector<Cylinder>& rods;
  const std::vector<Solid>& solids;
  const std::optional<Plate>& plate;
  std::vector<Eigen::Vector3d> rod_centre, solid_centre;
  std::vector<double> rod_radius, solid_radius;
  Eigen::Vector3d plate_centre = Eigen::Vector3d::Zero();
  double plate_radius = 0.0;

  World(const std::vector<Cylinder>& r, const std::vector<Solid>& s, const std::optional<Plate>& p)
      : rods(r), solids(s), plate(p) {
    for (const Cylinder& c : rods) {
      rod_centre.push_back(c.A + 0.5 * c.L * c.u);
      rod_radius.push_back(0.5 * c.L + c.r);
    }
    for (const Solid& b : solids) {
      solid_centre.push_back(b.X_CS.translation());
      solid_radius.push_back(b.shape == Body::Shape::kBox ? b.half.norm()
                                                          : std::hypot(b.half.x(), b.half.z()));
    }
    if (plate) {
      const Eigen::Vector2d mid = 0.5 * (plate->lo + plate->hi);
      plate_centre = plate->R * Eigen::Vector3d(mid.x(), mid.y(), 0.0) + plate->t;
      plate_radius = 0.5 * (plate->hi - plate->lo).norm();
    }
  }

  /// Does anything (but rod `skip_rod`) meet the segment o + t d, t in (0, t_max)?
  bool blocked(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max,
               int skip_rod = -1) const {
    for (std::size_t k = 0; k < rods.size(); ++k)
      if (static_cast<int>(k) != skip_rod && near(rod_centre[k], rod_radius[k], o, d, t_max) &&
          intersect(rods[k], o, d, nullptr) < t_max)
        return true;
    for (std::size_t k = 0; k < solids.size(); ++k)
      if (near(solid_centre[k], solid_radius[k], o, d, t_max) &&
          intersect(solids[k], o, d, nullptr) < t_max)
        return true;
    return plate && near(plate_centre, plate_radius, o, d, t_max) &&
           intersect(*plate, o, d, nullptr) < t_max;
  }
};

/// Blinn-Phong under the directional light, with ambient, for a surface of unit normal n
/// seen along d from C; `lit` is false in shadow. `limb` darkens grazing views (metal
/// reflecting the dark surroundings).
double shade(double albedo, double specular, double shininess, double limb, const Look& look,
             Eigen::Vector3d n, const Eigen::Vector3d& d, bool lit) {
  const Eigen::Vector3d v = -d.normalized();
  if (n.dot(v) < 0.0) n = -n;
  const double nv = n.dot(v);
  double value = albedo * look.ambient;
  if (lit) {
    const double nl = n.dot(look.light_C);
    if (nl > 0.0) {
      const Eigen::Vector3d h = (look.light_C + v).normalized();
      value += look.light *
               (albedo * nl + 255.0 * specular * std::pow(std::max(0.0, n.dot(h)), shininess));
    }
  }
  return value * (limb > 0.0 ? std::pow(nv, limb) : 1.0);
}

struct BoardDrawing {
  std::optional<Plate> plate;
  cv::Mat texture;
  double ppm = 0.0;
};

BoardDrawing board_drawing(const CameraModel& camera, const BoardSpec& board,
                           const RenderOptions& options, const Eigen::Isometry3d& X_CT) {
  BoardDrawing b;
  if (!options.draw_board) return b;
  Plate p;
  p.R = X_CT.linear();
  p.t = X_CT.translation();
  p.lo = board.top_left_T();
  p.hi = p.lo + board.size();
  p.facing = p.R.col(2).dot(p.t) > 0.0;
  b.plate = p;
  if (p.facing) {
    const double f = std::max(camera.K(0, 0), camera.K(1, 1));
    const double z_min = std::max(0.05, p.t.z() - 0.5 * board.size().norm());
    double ppm =
        std::clamp(f * options.supersampling / z_min, 500.0, 4096.0 / board.size().maxCoeff());
    ppm = std::max(1.0, std::ceil(board.square * ppm)) / board.square;
    b.ppm = ppm;
    b.texture = board_image(board, ppm);
    PMCAL_THROW_UNLESS(b.texture.type() == CV_8UC1 && !b.texture.empty(), InputError,
                       "render: board image of '{}' is not an 8-bit grey image", board.text());
  }
  return b;
}

/// Row footprints: rods from their axes, bodies from their corners, the board from its outline.
Footprint footprint(const CameraModel& camera, const std::vector<Eigen::Vector3d>& points,
                    double margin) {
  Footprint fp(camera.height);
  for (const Eigen::Vector3d& p : points)
    if (p.z() <= kMinDepth) {
      fp.everywhere(camera.width);
      return fp;
    }
  std::vector<Eigen::Vector2d> px;
  for (const Eigen::Vector3d& p : points) {
    const std::optional<Eigen::Vector2d> q = camera.project(p);
    if (!q || !q->allFinite()) {
      fp.everywhere(camera.width);
      return fp;
    }
    px.push_back(*q);
  }
  for (std::size_t i = 0; i < px.size(); ++i)
    for (std::size_t j = i; j < px.size(); ++j) fp.add_segment(px[i], px[j], margin, camera.width);
  return fp;
}

std::vector<Eigen::Vector3d> corners(const Solid& s) {
  std::vector<Eigen::Vector3d> c;
  const Eigen::Vector3d h =
      s.shape == Body::Shape::kBox ? s.half : Eigen::Vector3d(s.half.x(), s.half.x(), s.half.z());
  for (int k = 0; k < 8; ++k)
    c.push_back(s.X_CS * Eigen::Vector3d((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(),
                                         (k & 4) ? h.z() : -h.z()));
  return c;
}

/// One primary ray: the nearest of the candidate objects (indices as in the footprints:
/// rods, then bodies, then the board), shaded under the light with its shadow ray.
struct Tracer {
  const std::vector<Cylinder>& cylinders;
  const std::vector<Solid>& solids;
  const BoardDrawing& bd;
  const World& world;
  const Look& look;

  /// False when the ray meets none of them; else its radiance and depth.
  bool trace(const Eigen::Vector3d& d, const std::vector<int>& cand, double* value,
             double* depth) const {
    const int n_rods = static_cast<int>(cylinders.size()),
              n_solids = static_cast<int>(solids.size());
    double t_best = kInf;
    int what = -1;  // the object hit
    Eigen::Vector3d n, nk;
    Eigen::Vector2d p_T;
    for (const int k : cand) {
      double t = kInf;
      if (k < n_rods)
        t = render_detail::intersect(cylinders[k], d, &nk);
      else if (k < n_rods + n_solids)
        t = intersect(solids[k - n_rods], Eigen::Vector3d::Zero(), d, &nk);
      else
        t = render_detail::intersect(*bd.plate, d, &p_T), nk = bd.plate->R.col(2);
      if (t < t_best) t_best = t, what = k, n = nk;
    }
    if (what < 0) return false;
    const Eigen::Vector3d p = t_best * d;
    const Eigen::Vector3d n_out = n.dot(d) < 0.0 ? n : Eigen::Vector3d(-n);
    const bool lit =
        n_out.dot(look.light_C) > 0.0 &&
        !world.blocked(p + kShadowBias * n_out, look.light_C, kInf, what < n_rods ? what : -1);
    double v;
    if (what < n_rods) {
      v = shade(look.rod_albedo, look.rod_specular, look.rod_shininess, look.rod_limb, look, n, d,
                lit);
    } else if (what < n_rods + n_solids) {
      v = shade(solids[what - n_rods].albedo, look.body_specular, 10.0, 0.0, look, n, d, lit);
    } else if (bd.plate->facing) {
      const double texel = bilinear(bd.texture, (p_T.x() - bd.plate->lo.x()) * bd.ppm - 0.5,
                                    (p_T.y() - bd.plate->lo.y()) * bd.ppm - 0.5) /
                           255.0;
      v = shade(look.board_black + texel * (look.board_white - look.board_black),
                look.board_specular, look.board_shininess, 0.0, look, n, d, lit);
    } else {
      v = shade(95.0, 0.0, 1.0, 0.0, look, n, d, lit);
    }
    *value = v;
    *depth = p.z();
    return true;
  }
};

}  // namespace

Look draw_look(const RenderOptions& options, const Eigen::Vector3d& up_C, double focus_depth) {
  Look look;
  look.seed = options.seed * 0x9e3779b97f4a7c15ULL + 0x632be59bd9b4e019ULL;
  std::mt19937_64 rng(look.seed);
  const auto u = [&](double lo, double hi) { return uniform(rng, lo, hi); };
  const bool strong = options.realism == Realism::kWorkshop;
  // The light: from above (up_C), tilted by a random angle toward a random azimuth.
  const Eigen::Vector3d e1 = up_C.unitOrthogonal(), e2 = up_C.cross(e1);
  const double tilt = strong ? u(0.0, 0.5) : u(0.25, 0.6), azimuth = u(0.0, 2.0 * M_PI);
  look.light_C =
      (std::cos(tilt) * up_C + std::sin(tilt) * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2))
          .normalized();
  look.ambient = strong ? u(0.08, 0.18) : u(0.25, 0.35);
  // Exposure: a white surface facing the light reaches about 0.85 to 1 of full scale.
  look.light = strong ? u(0.85, 1.1) : u(0.8, 1.0);
  const double exposure = (strong ? u(0.85, 1.0) : u(0.85, 0.95)) / (look.ambient + look.light);
  look.ambient *= exposure;
  look.light *= exposure;
  look.rod_albedo = strong ? u(170, 200) : u(170, 190);
  look.rod_specular = strong ? u(0.8, 1.4) : u(0.3, 0.6);
  look.rod_shininess = strong ? u(40, 80) : u(20, 40);
  look.rod_limb = strong ? u(0.4, 0.8) : u(0.1, 0.3);
  look.board_specular = strong ? u(0.1, 0.3) : u(0.02, 0.08);
  look.board_shininess = strong ? u(10, 30) : 8.0;
  look.body_specular = strong ? 0.15 : 0.08;
  look.background = std::clamp(options.background + (strong ? u(-20, 30) : u(-10, 10)), 0.0, 255.0);
  look.clutter_contrast = strong ? u(45, 70) : u(15, 30);
  look.clutter_boxes = strong ? 40 : 12;
  look.clutter_lines = strong ? 30 : 8;
  look.clutter_stripes = strong ? 6 : 2;
  look.clutter_rod_lines = strong ? 8 : 2;
  look.photo_chance = strong ? 0.7 : 0.3;
  look.vignetting = strong ? u(0.25, 0.4) : u(0.1, 0.2);
  look.gradient = strong ? u(0.15, 0.3) : u(0.05, 0.12);
  look.gradient_angle = u(0.0, 2.0 * M_PI);
  look.defocus_px = strong ? u(1.2, 2.0) : u(0.5, 0.9);
  look.focus_depth = focus_depth * u(0.92, 1.08);
  look.motion_px = strong ? u(0.3, 1.2) : u(0.0, 0.5);
  look.motion_angle = u(0.0, M_PI);
  look.read_noise = strong ? u(2.0, 3.0) : u(1.0, 1.8);
  look.shot_gain = strong ? u(0.05, 0.08) : u(0.015, 0.03);
  look.gamma = strong ? u(0.8, 1.25) : u(0.9, 1.1);
  look.jpeg_quality = strong ? static_cast<int>(u(70, 86)) : 92;
  if (!options.jpeg) look.jpeg_quality = 0;
  return look;
}

std::vector<Solid> place_bodies(const std::vector<Body>& bodies, const Eigen::Isometry3d& X_CB,
                                const Eigen::Isometry3d& X_CE, const std::vector<RodTruth>& rods) {
  std::vector<Solid> solids;
  for (const Body& b : bodies) {
    Eigen::Isometry3d X_CF = X_CB;
    if (b.frame == Body::Frame::kEndEffector) X_CF = X_CE;
    if (b.frame == Body::Frame::kRodA || b.frame == Body::Frame::kRodB) {
      PMCAL_THROW_UNLESS(b.rod >= 0 && b.rod < static_cast<int>(rods.size()), InputError,
                         "render: body '{}' is attached to rod {}, but the mechanism has {} rods",
                         b.name, b.rod, rods.size());
      X_CF.translation() = b.frame == Body::Frame::kRodA ? rods[b.rod].A_C : rods[b.rod].B_C;
    }
    Solid s;
    s.shape = b.shape;
    s.X_CS = X_CF * b.X_FS;
    s.half = 0.5 * b.size;
    if (b.shape == Body::Shape::kCylinder)
      s.half = Eigen::Vector3d(0.5 * b.size.x(), 0.5 * b.size.x(), 0.5 * b.size.z());
    s.albedo = b.albedo;
    solids.push_back(s);
  }
  return solids;
}

void draw_realistic(const CameraModel& camera, const BoardSpec& board,
                    const std::vector<Cylinder>& cylinders, const std::vector<Solid>& solids,
                    const Eigen::Vector3d& up_C, const RenderOptions& options, Rendering& out) {
  const BoardDrawing bd = board_drawing(camera, board, options, out.X_CT);
  const World world(cylinders, solids, bd.plate);
  const Look look = draw_look(options, up_C, bd.plate ? bd.plate->t.z() : 2.0);
  out.light_C = look.light_C;

  // Footprints, and the rods' image directions for the clutter.
  const double f = std::max(camera.K(0, 0), camera.K(1, 1));
  const double lens_margin = camera.distortion.size() > 0 ? 1.5 : 1.2;
  std::vector<Footprint> fps;
  std::vector<Eigen::Vector2d> rod_dirs;
  for (const Cylinder& c : cylinders) {
    std::vector<Eigen::Vector3d> axis;
    double z_min = kInf;
    for (int k = 0; k <= 64; ++k) {
      axis.push_back(c.A + (c.L * k / 64.0) * c.u);
      z_min = std::min(z_min, axis.back().z() - c.r);
    }
    Footprint fp(camera.height);
    if (z_min <= kMinDepth)
      fp.everywhere(camera.width);
    else
      fp.add_polyline(camera, axis, lens_margin * f * c.r / z_min + 3.0);
    fps.push_back(std::move(fp));
    const auto a = camera.project(c.A), b = camera.project(c.A + c.L * c.u);
    if (a && b && (*b - *a).norm() > 1.0) rod_dirs.push_back((*b - *a).normalized());
  }
  for (const Solid& s : solids) fps.push_back(footprint(camera, corners(s), 3.0));
  if (bd.plate) {
    const Plate& p = *bd.plate;
    std::vector<Eigen::Vector3d> c;
    for (const Eigen::Vector2d q :
         {p.lo, Eigen::Vector2d(p.hi.x(), p.lo.y()), p.hi, Eigen::Vector2d(p.lo.x(), p.hi.y())})
      c.push_back(p.R * Eigen::Vector3d(q.x(), q.y(), 0.0) + p.t);
    fps.push_back(footprint(camera, c, 3.0));
  }
  cv::Mat radiance = clutter_background(camera, look, rod_dirs);
  cv::Mat depth(camera.height, camera.width, CV_32FC1, cv::Scalar(kFar));
  const int ss = options.supersampling;
  const Tracer tracer{cylinders, solids, bd, world, look};
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& range) {
    std::vector<int> cand;
    for (int y = range.start; y < range.end; ++y) {
      float* row = radiance.ptr<float>(y);
      float* zrow = depth.ptr<float>(y);
      for (int x = 0; x < camera.width; ++x) {
        cand.clear();
        for (std::size_t k = 0; k < fps.size(); ++k)
          if (x >= fps[k].lo[y] && x <= fps[k].hi[y]) cand.push_back(static_cast<int>(k));
        if (cand.empty()) continue;
        double sum = 0.0, zsum = 0.0;
        for (int j = 0; j < ss; ++j)
          for (int i = 0; i < ss; ++i) {
            const Eigen::Vector3d d =
                ray(camera, x - 0.5 + (i + 0.5) / ss, y - 0.5 + (j + 0.5) / ss);
            double v = row[x], z = kFar;
            tracer.trace(d, cand, &v, &z);
            sum += v;
            zsum += z;
          }
        row[x] = static_cast<float>(sum / (ss * ss));
        zrow[x] = static_cast<float>(zsum / (ss * ss));
      }
    }
  });

  // Visible fraction of each rod axis: inside the image, its ray from C meeting no
  // other rod, no body and not the board before it.
  for (std::size_t k = 0; k < cylinders.size(); ++k)
    out.rods[k].visible_fraction = visible_fraction(camera, cylinders[k], [&](const Eigen::Vector3d& p) {
      return world.blocked(Eigen::Vector3d::Zero(), p, 1.0, static_cast<int>(k));
    });
  out.image = optics_and_sensor(radiance, depth, look, options.blur_sigma_px, options.noise_sd);
}

}  // namespace render_detail
}  // namespace pmcal
