#include "pmcal/observers/legs/legs_observer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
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

/// Whether the axis found is this rod's, and its line trusted: reported when not.
/// Sets `line_measured` (else only the direction is kept).
bool accept_axis(const AxisEstimate& axis, const PredictedRod& rod, const LimbSearch& ls,
                 const std::string& what, ObserverReport& report, bool& line_measured) {
  const Eigen::Vector3d &u = axis.u, &p = axis.p;
  if (!u.allFinite() || !p.allFinite() || !std::isfinite(axis.var_u + axis.var_p) || p.z() <= 0) {
    report.missing.push_back(what + ": edges give no valid axis");
    return false;
  }
  if (std::acos(std::clamp(u.dot(rod.u), -1.0, 1.0)) > 0.2) {
    report.missing.push_back(what + ": edges disagree with the prediction");
    return false;
  }
  // The range from the apparent width is wrong when a limb found is a parallel rod's:
  // the direction is still right (eq. 7 holds for any two planes along u), not the line.
  // With a parallel rod within reach of the edge search, which edge is whose cannot be
  // told from one edge profile: the line is not trusted even when its range fits.
  const Eigen::Vector3d p0 = rod.A - rod.A.dot(rod.u) * rod.u;
  const bool range_agrees = std::abs(p.norm() / p0.norm() - 1.0) <= kMaxRangeError;
  line_measured = range_agrees && !ls.parallel_beside;
  if (!line_measured && !ls.beside_only_parallel) {
    report.missing.push_back(
        range_agrees
            ? fmt::format("{}: a parallel rod and another rod beside it: its edges are ambiguous",
                          what)
            : fmt::format("{}: its apparent width puts it at {:.3g} m, the prediction at "
                          "{:.3g} m (an edge of something beside it?)",
                          what, p.norm(), p0.norm()));
    return false;
  }
  if (!line_measured)
    report.missing.push_back(fmt::format(
        "{}: line position (direction measured): a parallel rod beside it (apparent width: "
        "{:.3g} m away, predicted {:.3g} m)",
        what, p.norm(), p0.norm()));
  return true;
}

/// Rod k measured in `grey`: added to sample.rods and returned, or reported.
/// `sigma_guess`: the profile fit's start for the blur, updated to the one found.
std::optional<Measured> measure_rod(const SceneView& scene, std::size_t k, const cv::Mat& grey,
                                    Sample& sample, ObserverReport& report, double& sigma_guess) {
  const PredictedRod& rod = scene.rods[k];
  const std::string what = fmt::format("rod {}", k);
  double t0 = 0.0, t1 = 0.0;
  switch (rod_view(rod, t0, t1)) {
    case RodView::kBehindCamera: report.missing.push_back(what + ": behind the camera"); return {};
    case RodView::kEndOn: report.missing.push_back(what + ": seen end on"); return {};
    case RodView::kTooShort: report.missing.push_back(what + ": too short"); return {};
    case RodView::kSearchable: break;
  }
  Eigen::Vector3d h_pred[2];
  limb_planes(rod.A, rod.u, rod.r, h_pred[0], h_pred[1]);
  const auto a = scene.camera.project(rod.A + t0 * rod.u),
             b = scene.camera.project(rod.A + t1 * rod.u);
  const double length_px = a && b ? (*a - *b).norm() : 400.0;
  const int samples = std::clamp(static_cast<int>(length_px / kSampleSpacingPx), 10, 120);
  LimbSearch ls = search_limbs(scene, k, grey, h_pred, t0, t1, samples);
  if (ls.unhidden < 2 * kMinEdgePoints) {
    report.missing.push_back(
        what + (ls.total - ls.in_view >= ls.in_view - ls.unhidden ? ": out of view" : ": hidden"));
    return {};
  }
  const double f = scene.f;
  std::optional<LineFit> found[2];
  for (int j = 0; j < 2; ++j) {
    const Eigen::Vector3d& h = h_pred[j];
    const double nn = h.head<2>().norm();
    found[j] = fit_line(ls.edges[j], h.head<2>() / nn, -h.z() / nn, (kSearchPx + 1.0) / f, f);
  }
  if (!found[0] || !found[1] || found[0]->span < kMinSpanPx || found[1]->span < kMinSpanPx) {
    report.missing.push_back(fmt::format(
        "{}: too few edge points ({} and {} of {} searched)", what,
        found[0] ? found[0]->inliers.size() : ls.edges[0].size(),
        found[1] ? found[1]->inliers.size() : ls.edges[1].size(), ls.total));
    return {};
  }
  // The profile fit over the strip between the two limbs, at the stations where neither
  // limb is hidden; the gradient-peak lines if it fails.
  LineFit fits[2] = {*found[0], *found[1]};
  Eigen::Matrix4d cov_lines =
      Eigen::Vector4d(fits[0].var_offset, fits[0].var_angle, fits[1].var_offset, fits[1].var_angle)
          .asDiagonal();
  const double spacing_px = length_px / samples;
  int chunks = 0;
  std::vector<StripPixel> strip =
      collect_strip(scene, k, grey, h_pred, t0, t1, ls, fits, spacing_px, chunks);
  refine_limbs(std::move(strip), chunks, samples, spacing_px, f, fits, cov_lines, sigma_guess);
  const AxisEstimate axis = assemble_axis(fits[0], fits[1], h_pred, rod.r, rod.u, cov_lines, f);
  bool line_measured = false;
  if (!accept_axis(axis, rod, ls, what, report, line_measured)) return {};
  RodObservation obs = rod_observation(static_cast<int>(k), axis);
  if (!line_measured) direction_only(obs);
  // The measured axis between the points nearest the predicted ends, for the overlay.
  const auto end_px = [&](const Eigen::Vector3d& E) {
    return scene.camera.project(axis.p + (E - axis.p).dot(axis.u) * axis.u);
  };
  Measured m{sample.rods.size(), ls.brighter_inside > 0, ls.beside_only_parallel,
             {std::move(ls.edge_pixels), end_px(rod.A + t0 * rod.u), end_px(rod.A + t1 * rod.u)}};
  sample.rods.push_back(obs);
  return m;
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
  std::vector<Measured> measured;
  for (std::size_t k = 0; k < scene->rods.size(); ++k)
    if (auto m = measure_rod(*scene, k, grey, sample, report, sigma_guess))
      measured.push_back(std::move(*m));
  vote_contrast(sample, first, measured, report);
  if (overlay != nullptr) {
    std::vector<RodOverlay> drawn;
    for (Measured& m : measured) drawn.push_back(std::move(m.drawn));
    draw_rods(*overlay, drawn);
  }
  return report;
}

}  // namespace pmcal::legs
