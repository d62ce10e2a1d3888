#include "pmcal/observers/legs/legs_observer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "pmcal/core/error.hpp"
#include "pmcal/observers/legs/axis.hpp"
#include "pmcal/observers/legs/edge_search.hpp"
#include "pmcal/observers/legs/limbs.hpp"
#include "pmcal/observers/legs/line_fit.hpp"
#include "pmcal/observers/legs/overlay.hpp"
#include "pmcal/observers/legs/strip.hpp"
#include "pmcal/observers/legs/visibility.hpp"

namespace pmcal::legs {

namespace {

/// A measured rod: where in sample.rods, whether brighter than the background beside it,
/// whether only parallel rods are within reach, and what the overlay shows of it.
struct Measured {
  std::size_t index;
  bool brighter;
  bool beside_only_parallel;
  RodOverlay drawn;
};

/// The rods and the board in C at the nominal pose of `sample`; nullopt (reported) when
/// the nominal model has no pose for its joint values.
std::optional<SceneView> predict_scene(const ObserverContext& c, const Sample& sample,
                                       ObserverReport& report) {
  Eigen::VectorXd X;
  try {
    X = c.model->dkm(c.xi, sample.q);
  } catch (const Error& e) {
    report.missing.push_back(
        fmt::format("rods: no nominal pose for these joint values ({})", e.what()));
    return std::nullopt;
  }
  SceneView scene;
  scene.camera = c.camera;
  scene.f = 0.5 * (c.camera.K(0, 0) + c.camera.K(1, 1));
  for (const Rod& rod : c.model->legs(c.xi, X)) {
    PredictedRod p;
    p.A = c.setup->X_CB * rod.A;
    p.B = c.setup->X_CB * rod.B;
    p.L = (p.B - p.A).norm();
    p.u = (p.B - p.A) / p.L;
    p.r = rod.radius;
    scene.rods.push_back(p);
  }
  // The board hides what is behind it and brings edges of its own: predicted
  // from the nominal model, or where the board observer found it.
  scene.X_CT = sample.board ? sample.board->X_CT
                            : c.setup->X_CB * c.model->end_effector(c.xi, X) * c.setup->X_ET;
  scene.board_min = c.board.top_left_T();
  scene.board_max = scene.board_min + c.board.size();
  return scene;
}

/// A rod whose two limbs were found: what the axis is assembled from.
struct Candidate {
  std::size_t k = 0;
  LineFit fits[2];
  Eigen::Matrix4d cov_lines;  ///< of (offset, angle) of limb 1 then limb 2
  Eigen::Vector3d h_pred[2];
  double t0 = 0.0, t1 = 0.0, r = 0.0;  ///< searched from A + t0 u to A + t1 u; radius
  LimbSearch ls;
  AxisEstimate axis;         ///< from its own limbs (eq. 7)
  std::string evidence = "limbs";
  bool profiled = false;  ///< the limbs from the profile fit, not the gradient-peak lines
  double chi2 = std::numeric_limits<double>::quiet_NaN();
};

void refuse(ObserverReport& report, std::size_t k, const std::string& reason) {
  report.missing.push_back(fmt::format("rod {}: {}", k, reason));
  report.objects.push_back({fmt::format("rod {}", k), false, "", reason});
}

/// The limb planes of candidate c moved by d = (offset, angle) of limb 1 then limb 2.
void limb_planes_moved(const Candidate& c, const double* d, Eigen::Vector3d& h1,
                       Eigen::Vector3d& h2) {
  h1 = limb_plane_of_line(c.fits[0].n, c.fits[0].centre, d[0], d[1], c.h_pred[0]);
  h2 = limb_plane_of_line(c.fits[1].n, c.fits[1].centre, d[2], d[3], c.h_pred[1]);
}

/// The interpretation plane of the axis (through C and the image midline): h1 - h2, as
/// h1 . p = h2 . p = r on the axis. Shading that moves both limbs inwards alike leaves it.
Eigen::Vector3d midline_plane(const Eigen::Vector3d& h1, const Eigen::Vector3d& h2) {
  return (h1 - h2).normalized();
}

/// Rods declared parallel (MechanismModel::parallel_rod_groups) whose limbs were all found:
/// their midline planes meet along the common direction u (the vanishing point of their
/// image axes), over the rods' spacing instead of one rod's width. Where its covariance is
/// smaller than the rod's own (eq. 7), the rod takes it. The rods then share u's error: its
/// covariance is doubled in each, so that a consumer taking them as independent counts
/// that information once. The axis point p stays in the rod's midline plane, at the range
/// its apparent width gives, or (when better conditioned) at the range where the rods lie
/// their predicted offset `offset[a]` (A_a - A_0 across u, from the nominal geometry, sd
/// kOffsetSd per axis) apart. chi2: the rods' own directions against u, per dof.
constexpr double kOffsetSd = 1e-3;  // m

void vanishing_point(std::vector<Candidate*> group, const std::vector<Eigen::Vector3d>& offset,
                     double f) {
  const std::size_t n = group.size();
  const auto N = static_cast<Eigen::Index>(n);
  // (u, p from the width, p from the offsets) for line parameters and offset errors d.
  const auto solve = [&](const Eigen::VectorXd& d, Eigen::Vector3d& u,
                         std::vector<Eigen::Vector3d>& p_width,
                         std::vector<Eigen::Vector3d>& p_offset) {
    std::vector<Eigen::Vector3d> planes(n), w(n);
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (std::size_t a = 0; a < n; ++a) {
      Eigen::Vector3d h1, h2;
      limb_planes_moved(*group[a], d.data() + 4 * a, h1, h2);
      planes[a] = midline_plane(h1, h2);
      S += planes[a] * planes[a].transpose();
    }
    u = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S).eigenvectors().col(0);
    if (u.dot(group[0]->axis.u) < 0) u = -u;
    p_width.resize(n);
    p_offset.resize(n);
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3 * (N - 1), N);
    Eigen::VectorXd b(3 * (N - 1));
    for (std::size_t a = 0; a < n; ++a) {
      Eigen::Vector3d h1, h2, ua, pa;
      limb_planes_moved(*group[a], d.data() + 4 * a, h1, h2);
      axis_from_limbs(h1, h2, group[a]->r, u, ua, pa);  // eq. 7: range from the width
      w[a] = planes[a].cross(u).normalized();  // across u in the midline plane
      if (w[a].dot(group[a]->axis.p) < 0) w[a] = -w[a];
      p_width[a] = pa.norm() * w[a];
      if (a == 0) continue;
      // p_a - p_0 = the offset across u.
      const auto row = 3 * static_cast<Eigen::Index>(a - 1);
      const Eigen::Vector3d o = offset[a] + d.segment<3>(4 * N + row);
      M.block<3, 1>(row, static_cast<Eigen::Index>(a)) = w[a];
      M.block<3, 1>(row, 0) = -w[0];
      b.segment<3>(row) = o - o.dot(u) * u;
    }
    const Eigen::VectorXd range = M.colPivHouseholderQr().solve(b);
    for (std::size_t a = 0; a < n; ++a) p_offset[a] = range[static_cast<Eigen::Index>(a)] * w[a];
  };
  Eigen::VectorXd d = Eigen::VectorXd::Zero(4 * N + 3 * (N - 1));
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d.size(), d.size());
  for (std::size_t a = 0; a < n; ++a) {
    Eigen::Matrix4d c = group[a]->cov_lines;
    // The width bias (axis.hpp): both limbs apart together.
    const Eigen::Vector4d width(1, 0, 1, 0);
    c += std::pow(kWidthBiasPx / f, 2) * width * width.transpose();
    const auto at = 4 * static_cast<Eigen::Index>(a);
    cov.block<4, 4>(at, at) = c;
  }
  cov.bottomRightCorner(3 * (N - 1), 3 * (N - 1)).diagonal().setConstant(kOffsetSd * kOffsetSd);
  Eigen::Vector3d u;
  std::vector<Eigen::Vector3d> p_width, p_offset;
  solve(d, u, p_width, p_offset);
  Eigen::MatrixXd J(9 * N, d.size());
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const double step = 1e-3 * std::sqrt(cov(i, i));
    Eigen::Vector3d up, um;
    std::vector<Eigen::Vector3d> wp, wm, op, om;
    d[i] = step;
    solve(d, up, wp, op);
    d[i] = -step;
    solve(d, um, wm, om);
    d[i] = 0.0;
    for (std::size_t a = 0; a < n; ++a) {
      const auto row = 9 * static_cast<Eigen::Index>(a);
      J.block<3, 1>(row, i) = (up - um) / (2 * step);
      J.block<3, 1>(row + 3, i) = (wp[a] - wm[a]) / (2 * step);
      J.block<3, 1>(row + 6, i) = (op[a] - om[a]) / (2 * step);
    }
  }
  for (std::size_t a = 0; a < n; ++a) {
    Candidate& c = *group[a];
    const Eigen::MatrixXd Ja = J.middleRows(9 * static_cast<Eigen::Index>(a), 9);
    const Eigen::MatrixXd cov_a = Ja * cov * Ja.transpose();
    const Eigen::Matrix3d cov_u = cov_a.topLeftCorner<3, 3>();
    const Eigen::Matrix3d cov_own = c.axis.cov.topLeftCorner<3, 3>();
    // Consistency of the rod's own direction with the common one (2 dof across u).
    const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
    Eigen::Matrix<double, 2, 3> E;
    E << e1.transpose(), e2.transpose();
    const Eigen::Vector2d e = E * (c.axis.u - u);
    c.chi2 = e.dot((E * (cov_own + cov_u) * E.transpose()).ldlt().solve(e)) / 2;
    if (!(2.0 * cov_u.trace() < cov_own.trace()) || !cov_a.allFinite()) continue;
    const bool by_offset = p_offset[a].allFinite() &&
                           cov_a.block<3, 3>(6, 6).trace() < cov_a.block<3, 3>(3, 3).trace();
    const Eigen::Index at = by_offset ? 6 : 3;
    Eigen::Matrix<double, 6, 6> up;
    up << cov_a.block<3, 3>(0, 0), cov_a.block<3, 3>(0, at), cov_a.block<3, 3>(at, 0),
        cov_a.block<3, 3>(at, at);
    Eigen::Matrix<double, 6, 6> S = Eigen::Matrix<double, 6, 6>::Identity();
    S.topLeftCorner<3, 3>() *= std::sqrt(2.0);  // the shared error counted once (above)
    c.axis.u = u;
    c.axis.p = by_offset ? p_offset[a] : p_width[a];
    c.axis.cov = S * up * S;
    c.axis.var_u = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c.axis.cov.topLeftCorner<3, 3>())
                       .eigenvalues()(2);
    c.axis.var_p =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c.axis.cov.bottomRightCorner<3, 3>())
            .eigenvalues()(2);
    c.evidence = by_offset ? "vanishing_point+offset" : "vanishing_point";
  }
}

/// Whether the axis found is this rod's, and its line trusted: reported when not.
/// Sets `line_measured` (else only the direction is kept) and `note` (what was not kept).
bool accept_axis(const AxisEstimate& axis, const PredictedRod& rod, const LimbSearch& ls,
                 std::size_t k, bool vanishing, ObserverReport& report, bool& line_measured,
                 std::string& note) {
  const Eigen::Vector3d &u = axis.u, &p = axis.p;
  if (!u.allFinite() || !p.allFinite() || !std::isfinite(axis.var_u + axis.var_p) || p.z() <= 0) {
    refuse(report, k, "edges give no valid axis");
    return false;
  }
  const double angle = std::acos(std::clamp(u.dot(rod.u), -1.0, 1.0));
  if (angle > 0.2) {
    refuse(report, k, fmt::format("edges disagree with the prediction ({:.0f} mrad)", 1e3 * angle));
    return false;
  }
  // The range from the apparent width is wrong when a limb found is a parallel rod's:
  // the direction is still right (eq. 7 holds for any two planes along u), not the line.
  // With a parallel rod within reach of the edge search, which edge is whose cannot be
  // told from one edge profile: the line is not trusted even when its range fits.
  const Eigen::Vector3d p0 = rod.A - rod.A.dot(rod.u) * rod.u;
  const bool range_agrees = std::abs(p.norm() / p0.norm() - 1.0) <= kMaxRangeError;
  line_measured = range_agrees && !ls.parallel_beside;
  // A direction from the vanishing point does not depend on the width: kept without the line.
  if (!line_measured && !ls.beside_only_parallel && !(vanishing && !range_agrees)) {
    refuse(report, k,
           range_agrees
               ? "a parallel rod and another rod beside it: its edges are ambiguous"
               : fmt::format("its apparent width puts it at {:.3g} m, the prediction at {:.3g} m "
                             "(an edge of something beside it?)",
                             p.norm(), p0.norm()));
    return false;
  }
  if (!line_measured) {
    note = range_agrees ? fmt::format("line position not kept: a parallel rod beside it "
                                      "(apparent width: {:.3g} m away, predicted {:.3g} m)",
                                      p.norm(), p0.norm())
                        : fmt::format("line position not kept: its apparent width puts it at "
                                      "{:.3g} m, the prediction at {:.3g} m",
                                      p.norm(), p0.norm());
    report.missing.push_back(fmt::format("rod {}: {} (direction measured)", k, note));
  }
  return true;
}

/// Rod k's two limbs found in `grey` and its axis from them (eq. 7), or reported.
/// `sigma_guess`: the profile fit's start for the blur, updated to the one found.
std::optional<Candidate> find_limbs(const SceneView& scene, std::size_t k, const cv::Mat& grey,
                                    ObserverReport& report, double& sigma_guess) {
  const PredictedRod& rod = scene.rods[k];
  Candidate c;
  c.k = k;
  c.r = rod.r;
  switch (rod_view(rod, c.t0, c.t1)) {
    case RodView::kBehindCamera: refuse(report, k, "behind the camera"); return {};
    case RodView::kEndOn: refuse(report, k, "seen end on"); return {};
    case RodView::kTooShort: refuse(report, k, "too short"); return {};
    case RodView::kSearchable: break;
  }
  limb_planes(rod.A, rod.u, rod.r, c.h_pred[0], c.h_pred[1]);
  const auto a = scene.camera.project(rod.A + c.t0 * rod.u),
             b = scene.camera.project(rod.A + c.t1 * rod.u);
  const double length_px = a && b ? (*a - *b).norm() : 400.0;
  const int samples = std::clamp(static_cast<int>(length_px / kSampleSpacingPx), 10, 120);
  c.ls = search_limbs(scene, k, grey, c.h_pred, c.t0, c.t1, samples);
  const LimbSearch& ls = c.ls;
  if (ls.unhidden < 2 * kMinEdgePoints) {
    refuse(report, k, ls.total - ls.in_view >= ls.in_view - ls.unhidden ? "out of view" : "hidden");
    return {};
  }
  const double f = scene.f;
  std::optional<LineFit> found[2];
  for (int j = 0; j < 2; ++j) {
    const Eigen::Vector3d& h = c.h_pred[j];
    const double nn = h.head<2>().norm();
    found[j] = fit_line(ls.edges[j], h.head<2>() / nn, -h.z() / nn, (kSearchPx + 1.0) / f, f);
  }
  if (!found[0] || !found[1] || found[0]->span < kMinSpanPx || found[1]->span < kMinSpanPx) {
    refuse(report, k,
           fmt::format("too few edge points ({} and {} of {} searched)",
                       found[0] ? found[0]->inliers.size() : ls.edges[0].size(),
                       found[1] ? found[1]->inliers.size() : ls.edges[1].size(), ls.total));
    return {};
  }
  // The profile fit over the strip between the two limbs, at the stations where neither
  // limb is hidden; the gradient-peak lines if it fails.
  c.fits[0] = *found[0];
  c.fits[1] = *found[1];
  c.cov_lines = Eigen::Vector4d(c.fits[0].var_offset, c.fits[0].var_angle, c.fits[1].var_offset,
                                c.fits[1].var_angle)
                    .asDiagonal();
  const double spacing_px = length_px / samples;
  int chunks = 0;
  std::vector<StripPixel> strip =
      collect_strip(scene, k, grey, c.h_pred, c.t0, c.t1, ls, c.fits, spacing_px, chunks);
  c.profiled =
      refine_limbs(std::move(strip), chunks, samples, spacing_px, f, c.fits, c.cov_lines, sigma_guess);
  c.axis = assemble_axis(c.fits[0], c.fits[1], c.h_pred, rod.r, rod.u, c.cov_lines, f);
  return c;
}

/// Candidate c accepted (added to sample.rods and returned) or reported.
std::optional<Measured> measure_rod(const SceneView& scene, Candidate& c, Sample& sample,
                                    ObserverReport& report) {
  const PredictedRod& rod = scene.rods[c.k];
  const AxisEstimate& axis = c.axis;
  bool line_measured = false;
  std::string note;
  if (!accept_axis(axis, rod, c.ls, c.k, c.evidence.rfind("vanishing_point", 0) == 0, report, line_measured,
                   note))
    return {};
  RodObservation obs = rod_observation(static_cast<int>(c.k), axis);
  if (!line_measured) direction_only(obs);
  report.objects.push_back({fmt::format("rod {}", c.k), true,
                            c.evidence + (c.profiled ? "+profile" : "+edges") +
                                (line_measured ? "" : "+direction_only"),
                            note,
                            c.chi2});
  // The measured axis between the points nearest the predicted ends, for the overlay.
  const auto end_px = [&](const Eigen::Vector3d& E) {
    return scene.camera.project(axis.p + (E - axis.p).dot(axis.u) * axis.u);
  };
  Measured m{sample.rods.size(), c.ls.brighter_inside > 0, c.ls.beside_only_parallel,
             {std::move(c.ls.edge_pixels), end_px(rod.A + c.t0 * rod.u),
              end_px(rod.A + c.t1 * rod.u)}};
  sample.rods.push_back(obs);
  return m;
}

/// Rod k's row of report.objects set to measured or not, with `reason`.
void set_status(ObserverReport& report, int k, bool measured, const std::string& reason) {
  for (ObjectStatus& o : report.objects)
    if (o.object == fmt::format("rod {}", k)) {
      if (!measured) o.evidence.clear();
      else if (o.evidence.find("direction_only") == std::string::npos) o.evidence += "+direction_only";
      o.measured = measured;
      o.reason = reason;
    }
}

/// The rods share one contrast with the background, bright or dark. A rod measured with
/// the other, where most are not, is the gap between two rods side by side in the image:
/// its two edges are theirs. `first` rods of sample.rods were there before.
void vote_contrast(Sample& sample, std::size_t first, std::vector<Measured>& measured,
                   ObserverReport& report) {
  int brighter = 0;
  for (const Measured& m : measured) brighter += m.brighter ? 1 : -1;
  if (brighter == 0) return;
  std::vector<RodObservation> kept(sample.rods.begin(),
                                   sample.rods.begin() + static_cast<std::ptrdiff_t>(first));
  std::vector<Measured> kept_measured;
  for (Measured& m : measured) {
    if (m.brighter == (brighter > 0)) {
      kept.push_back(sample.rods[m.index]);
      kept_measured.push_back(std::move(m));
    } else if (m.beside_only_parallel) {
      // The gap between this rod and its parallel neighbour: the direction holds.
      RodObservation obs = sample.rods[m.index];
      if (obs.m_C) {
        direction_only(obs);
        set_status(report, obs.rod, true, "line position not kept: the edges found bound the gap "
                                          "between it and the parallel rod beside it");
        report.missing.push_back(fmt::format(
            "rod {}: line position (direction measured): the edges found bound the gap "
            "between it and the parallel rod beside it",
            obs.rod));
      }
      kept.push_back(obs);
      kept_measured.push_back(std::move(m));
    } else {
      const std::string reason = fmt::format(
          "{} than the background, unlike the other rods: the gap between two rods?",
          m.brighter ? "brighter" : "darker");
      report.missing.push_back(fmt::format("rod {}: {}", sample.rods[m.index].rod, reason));
      set_status(report, sample.rods[m.index].rod, false, reason);
    }
  }
  sample.rods = std::move(kept);
  measured = std::move(kept_measured);
}

}  // namespace

ObserverReport observe_legs(const ObserverContext& c, const cv::Mat& grey, Sample& sample,
                            cv::Mat* overlay) {
  check_observer_image(c, grey, sample);
  PMCAL_THROW_UNLESS(c.model != nullptr && c.setup.has_value(), InputError,
                     "image '{}': the legs observer needs the mechanism and the camera pose",
                     sample.image);
  ObserverReport report;
  const std::optional<SceneView> scene = predict_scene(c, sample, report);
  if (!scene) return report;
  double sigma_guess = 0.8;  // px, blur of the profile fit's start
  const std::size_t first = sample.rods.size();
  std::vector<std::optional<Candidate>> found(scene->rods.size());
  for (std::size_t k = 0; k < scene->rods.size(); ++k)
    found[k] = find_limbs(*scene, k, grey, report, sigma_guess);
  for (const std::vector<int>& rods : c.model->parallel_rod_groups()) {
    std::vector<Candidate*> group;
    std::vector<Eigen::Vector3d> offset;
    for (int k : rods)
      if (k >= 0 && static_cast<std::size_t>(k) < found.size() && found[k] &&
          found[k]->axis.cov.allFinite()) {
        group.push_back(&*found[k]);
        offset.push_back(scene->rods[static_cast<std::size_t>(k)].A - scene->rods[group[0]->k].A);
      }
    if (group.size() >= 2) vanishing_point(group, offset, scene->f);
  }
  std::vector<Measured> measured;
  for (auto& candidate : found)
    if (candidate)
      if (auto m = measure_rod(*scene, *candidate, sample, report)) measured.push_back(std::move(*m));
  vote_contrast(sample, first, measured, report);
  if (overlay != nullptr) {
    std::vector<RodOverlay> drawn;
    for (Measured& m : measured) drawn.push_back(std::move(m.drawn));
    draw_rods(*overlay, drawn);
    std::vector<RodLabel> labels;
    for (const ObjectStatus& o : report.objects) {
      const std::size_t k = std::stoul(o.object.substr(4));  // "rod k"
      const PredictedRod& rod = scene->rods[k];
      const auto a = scene->camera.project(rod.A), b = scene->camera.project(rod.B);
      if (!a || !b) continue;
      labels.push_back({*a, *b, fmt::format("{} {}", k, o.measured ? o.evidence : o.reason),
                        o.measured});
    }
    draw_labels(*overlay, labels);
  }
  return report;
}

}  // namespace pmcal::legs
