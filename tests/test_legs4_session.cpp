// The four-step legs method (legs4) on the default experiment's session: the locked sets
// that the experiment selects are visible to the renderer, and the method's bias on
// direct observations.
#include <fmt/format.h>

#include <cstdio>
#include <random>

#include "fixed_point.hpp"
#include "legs_four_step.hpp"
#include "pmcal/experiment/experiment.hpp"
#include "pmcal/experiment/session.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;

namespace {

const PluginLoader& loader() {
  static const PluginLoader l({PMCAL_TEST_PLUGIN_DIR});
  return l;
}

}  // namespace

TEST_CASE("legs4 debug", "[.debug]") {
  const ExperimentConfig config = default_experiment(loader());
  const SessionSpec& spec = config.session;
  const std::vector<Sample> joints = session_joints(spec);
  NoiseLevels noise;
  noise.leg_direction = 6.7e-3;
  noise.leg_moment = 1e-6;
  noise.board_position = 3.3e-4;
  noise.board_angle = 1.9e-3;
  for (int trial = 1; trial <= 5; ++trial) {
    const std::vector<Sample> obs = direct_observations(spec, joints, noise, trial);
    const FourStepResult r = legs_four_step(*spec.model, spec.nominal, obs);
    const std::vector<Sample> exact = true_observations(spec, joints, noise);
    const FourStepResult t = legs_four_step(*spec.model, spec.nominal, exact);
    std::printf("trial %d:", trial);
    for (const char* n : {"H", "q02", "q03", "q04", "S", "D", "L"})
      std::printf(" %s %+.2f", n, 1e3 * (r.geometry.value(n) - spec.truth.value(n)));
    std::printf(" | A0 err mm:");
    for (int i = 0; i < 4; ++i) std::printf(" %.2f", 1e3 * (r.A0_C[i] - t.A0_C[i]).norm());
    std::printf(" xB %.3f mrad\n", 1e3 * (r.x_B_C - t.x_B_C).norm());
  }
}
