// The four-step legs method (legs4): its fixed-point estimator on synthetic lines through
// a known point, the locked sets of the default experiment seen through the renderer and
// the legs observer, and the method's bias on the default experiment's direct path.
#include <cmath>
#include <cstdio>
#include <random>

#include "fixed_point.hpp"
#include "legs_four_step.hpp"
#include "pmcal/core/so3.hpp"
#include "pmcal/experiment/experiment.hpp"
#include "pmcal/experiment/session.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/observers/legs/legs_observer.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal_catch.hpp"

using Eigen::Vector3d;
using namespace pmcal;

namespace {

const PluginLoader& loader() {
  static const PluginLoader l({PMCAL_TEST_PLUGIN_DIR});
  return l;
}

/// Lines through X0 whose directions spread by about `spread` rad about -z, each
/// measured at a point p_k t_k from X0 (where the noise turns it), with per-line
/// noise: p moved across by sd_m[k], the direction turned by sd_u.
struct PencilOfLines {
  Vector3d X0{0.3, -0.2, 2.0};
  std::vector<Vector3d> u;
  std::vector<double> t, sd_m;
  double sd_u = 0.0;

  std::vector<legs4::MeasuredLine> draw(std::mt19937_64& rng) const {
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<legs4::MeasuredLine> out;
    for (std::size_t k = 0; k < u.size(); ++k) {
      const Vector3d p_true = X0 + t[k] * u[k];
      const auto across = [&](double sd) {
        const Vector3d v(sd * g(rng), sd * g(rng), sd * g(rng));
        return Vector3d(v - v.dot(u[k]) * u[k]);
      };
      legs4::MeasuredLine l;
      l.p = p_true + across(sd_m[k]);
      l.u = (exp_so3(across(sd_u)) * u[k]).normalized();
      l.cov.setZero();
      l.cov.topLeftCorner<3, 3>() = sd_u * sd_u * Eigen::Matrix3d::Identity();
      l.cov.bottomRightCorner<3, 3>() = sd_m[k] * sd_m[k] * Eigen::Matrix3d::Identity();
      out.push_back(l);
    }
    return out;
  }
};

PencilOfLines pencil(int n, double spread) {
  PencilOfLines P;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    P.u.push_back(Vector3d(spread * std::cos(a), spread * std::sin(a), -1.0).normalized());
    P.t.push_back(0.3 + 1.2 * k / (n - 1));           // 0.3 .. 1.5 m from the joint
    P.sd_m.push_back(k % 3 == 0 ? 20e-3 : 2e-3);      // a third of the lines 10 times worse
  }
  return P;
}

/// Mean and RMS of the error of `estimate` over `trials` draws of P.
template <typename F>
std::pair<Vector3d, double> monte_carlo(const PencilOfLines& P, int trials, F&& estimate) {
  std::mt19937_64 rng(5);
  Vector3d mean = Vector3d::Zero();
  double sq = 0;
  for (int i = 0; i < trials; ++i) {
    const Vector3d e = estimate(P.draw(rng)) - P.X0;
    mean += e;
    sq += e.squaredNorm();
  }
  return {mean / trials, std::sqrt(sq / trials)};
}

Vector3d weighted(const std::vector<legs4::MeasuredLine>& lines) {
  std::vector<legs4::PivotLine> pl;
  for (const auto& l : lines) pl.push_back({0, 0.0, l});
  return legs4::fit_pivots(pl, 1, false, false).J[0];
}

}  // namespace

TEST_CASE("the fixed point of noise-free lines is exact, with or without the joint's travel",
          "[legs4]") {
  PencilOfLines P = pencil(6, 0.1);
  std::mt19937_64 rng(1);
  for (double& s : P.sd_m) s = 0.0;
  const auto lines = P.draw(rng);
  CHECK((legs4::unweighted_intersection(lines) - P.X0).norm() < 1e-12);
  CHECK((weighted(lines) - P.X0).norm() < 1e-12);
  // Two rods whose joints J_r + q d move along d, seen at two encoder values each.
  const Vector3d d = Vector3d(1, 0.2, -0.1).normalized(), J1(0.1, 0.4, 1.8);
  std::vector<legs4::PivotLine> pivots;
  for (const double q : {-0.15, 0.15})
    for (int r = 0; r < 2; ++r) {
      PencilOfLines Q = P;
      Q.X0 = (r == 0 ? P.X0 : J1) + q * d;
      for (const auto& l : Q.draw(rng)) pivots.push_back({r, q, l});
    }
  const legs4::PivotFit fit = legs4::fit_pivots(pivots, 2, true, true);
  CHECK((fit.d - d).norm() < 1e-9);
  CHECK((fit.J[0] - P.X0).norm() < 1e-9);
  CHECK((fit.J[1] - J1).norm() < 1e-9);
  CHECK(fit.rms_distance < 1e-9);
}

TEST_CASE("the weighted fixed point beats the unweighted intersection on unequal lines",
          "[legs4]") {
  // Six lines spread by 0.1 rad (the locked sets' order), measured 0.3 to 1.5 m from the
  // joint, two of them ten times noisier in position; 1 mrad of direction noise.
  PencilOfLines P = pencil(6, 0.1);
  P.sd_u = 1e-3;
  const int trials = 4000;
  const auto [mean_old, rms_old] = monte_carlo(P, trials, legs4::unweighted_intersection);
  const auto [mean_new, rms_new] = monte_carlo(P, trials, weighted);
  std::printf("fixed point, %d trials: unweighted mean error (%+.2f %+.2f %+.2f) mm, RMS %.2f mm; "
              "weighted (%+.2f %+.2f %+.2f) mm, RMS %.2f mm\n",
              trials, 1e3 * mean_old.x(), 1e3 * mean_old.y(), 1e3 * mean_old.z(), 1e3 * rms_old,
              1e3 * mean_new.x(), 1e3 * mean_new.y(), 1e3 * mean_new.z(), 1e3 * rms_new);
  CHECK(rms_new < 0.7 * rms_old);
  // Unbiased within 3 standard errors of the mean, per axis (the error is mostly along z).
  CHECK(mean_new.norm() < 3 * rms_new / std::sqrt(trials));
  CHECK(mean_new.norm() < mean_old.norm() + 3 * rms_old / std::sqrt(trials));
}

namespace {

/// What the renderer's truth and the legs observer give for the rods of leg `leg` in the
/// image of joints q (the truth rendered; the observer predicting from the nominal
/// geometry and the true camera pose).
struct LockedView {
  double min_visible = 1.0;  ///< smallest visible fraction of the leg's rods (renderer)
  int lines = 0;             ///< of the leg's rods measured with their line position
};

LockedView view_of(const SessionSpec& spec, const Eigen::VectorXd& q, int leg) {
  const Scene scene{spec.model.get(), spec.truth.values(), q, spec.setup, spec.camera, spec.board};
  const Rendering r = render(scene, spec.render);
  ObserverContext c;
  c.model = spec.model.get();
  c.xi = spec.nominal.values();
  c.camera = spec.camera;
  c.board = spec.board;
  c.setup = spec.setup;
  Sample sample;
  sample.q = q;
  sample.image = "locked";
  legs::observe_legs(c, r.image, sample, nullptr);
  const Eigen::VectorXd X = spec.model->dkm(spec.truth.values(), q);
  const std::vector<Rod> rods = spec.model->legs(spec.truth.values(), X);
  LockedView v;
  for (std::size_t k = 0; k < rods.size(); ++k) {
    if (rods[k].leg != leg) continue;
    v.min_visible = std::min(v.min_visible, r.rods[k].visible_fraction);
    for (const RodObservation& o : sample.rods) v.lines += o.rod == static_cast<int>(k) && o.m_C;
  }
  return v;
}

}  // namespace

TEST_CASE("the default experiment's locked sets show the locked leg's rods", "[legs4]") {
  const ExperimentConfig config = default_experiment(loader());
  const SessionSpec& spec = config.session;
  REQUIRE(spec.pose_set_kinds.count(pose_set_kinds::kLockedActuators) == 1);
  const std::vector<Sample> joints = session_joints(spec);
  const PoseBox box = spec.model->workspace_box();
  const Eigen::VectorXd centre = (box.lower + box.upper) / 2;
  int poses = 0, lines_new = 0, lines_old = 0, hidden_old = 0;
  for (int a = 0; a < spec.model->num_actuators(); ++a) {
    for (const Sample* s : select(joints, locked_set_name(a + 1))) {
      // Selected by the observer's prediction; checked by the renderer's ray casting.
      const LockedView v = view_of(spec, s->q, a);
      INFO("set " << s->set << ", image " << s->image);
      CHECK(v.min_visible >= 0.5);
      lines_new += v.lines;
      ++poses;
    }
    // The poses chosen without looking (before the selection).
    for (const double offset : {-0.15, 0.15})
      for (const auto& q :
           locked_actuator_set(*spec.model, spec.truth, centre, a, offset, spec.counts.locked)) {
        const LockedView v = view_of(spec, q, a);
        hidden_old += v.min_visible < 0.5;
        lines_old += v.lines;
      }
  }
  CHECK(poses == 8 * spec.counts.locked);
  std::printf("locked sets, %d poses: locked rods' lines measured by the observer (true camera "
              "pose) %d of %d, before the selection %d (%d poses with a locked rod less than half "
              "visible)\n",
              poses, lines_new, 2 * poses, lines_old, hidden_old);
  CHECK(lines_new > lines_old);
}

TEST_CASE("legs4 on the default experiment's direct path: L unbiased at a third of its noise",
          "[legs4]") {
  const ExperimentConfig config = default_experiment(loader());
  const SessionSpec& spec = config.session;
  const std::vector<Sample> joints = session_joints(spec);
  // The observers' noise of the default experiment (docs/experiments.md), times 0.3 and 1.
  for (const double scale : {0.3, 1.0}) {
    NoiseLevels noise;
    noise.board_position = scale * 0.33e-3;
    noise.board_angle = scale * 1.9e-3;
    noise.leg_direction = scale * 6.7e-3;
    noise.leg_moment = scale * 9.7e-3;
    const int trials = 40;
    const std::vector<std::string> names = {"L", "D", "q02", "q04"};
    std::vector<double> sums(names.size(), 0.0), sqs(names.size(), 0.0);
    for (int trial = 1; trial <= trials; ++trial) {
      const FourStepResult r = legs_four_step(*spec.model, spec.nominal,
                                              direct_observations(spec, joints, noise, 100 + trial));
      for (std::size_t n = 0; n < names.size(); ++n) {
        const double e = r.geometry.value(names[n]) - spec.truth.value(names[n]);
        sums[n] += e;
        sqs[n] += e * e;
      }
    }
    for (std::size_t n = 1; n < names.size(); ++n) {
      const double m = sums[n] / trials;
      std::printf("  %s error mean %+.2f mm, sd %.2f mm\n", names[n].c_str(), 1e3 * m,
                  1e3 * std::sqrt((sqs[n] - trials * m * m) / (trials - 1)));
    }
    const double sum = sums[0], sq = sqs[0];
    const double mean = sum / trials, sd = std::sqrt((sq - trials * mean * mean) / (trials - 1));
    std::printf("legs4, default session, noise x%.1f, %d trials: L error mean %+.2f mm, sd %.2f mm\n",
                scale, trials, 1e3 * mean, 1e3 * sd);
    // Before (F'_2's global minimum): +2.4 mm at x0.3 (sd 3.3) and +79 mm at x1 (sd 38).
    if (scale < 0.5) CHECK(std::abs(mean) < 3 * sd / std::sqrt(trials));
    CHECK(std::abs(mean) < 0.5 * sd + 1e-3);
  }
}
