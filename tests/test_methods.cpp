// The Method interface: error-term mixtures and method plugins (the I4's legs4)
// alike; a method refusing a mechanism it does not support; the pose sets a method
// asks for; the kernels' declarations that drive the Jacobian method.
#include <fmt/format.h>

#include <random>

#include "gough_kernel.hpp"
#include "h4_kernel.hpp"
#include "i4_scenario.hpp"
#include "pmcal/experiment/session.hpp"
#include "pmcal/identification/jacobian_method.hpp"
#include "pmcal/identification/method.hpp"
#include "pmcal_catch.hpp"

using namespace pmcal;

namespace {

const i4::I4Model kI4;
const NoiseLevels kNoise{1e-4, 5e-4, 1e-3, 1e-3};

const PluginLoader& loader() {
  static const PluginLoader l({PMCAL_TEST_PLUGIN_DIR}, false);
  return l;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// A noisy I4 session with every method's sets: the base sets, 20 identification and
/// 20 validation poses, and the locked-actuator sets (10 poses per locked value).
std::vector<Sample> full_session(std::uint64_t seed) {
  const Eigen::VectorXd xi = testing::i4_truth().values();
  std::vector<Sample> samples = testing::i4_session(kI4, testing::i4_truth(), 20, seed, kNoise);
  std::mt19937_64 rng(seed + 100);
  for (const auto& X : sample_workspace(kI4, testing::i4_truth(), 20, rng))
    samples.push_back(observe(kI4, xi, testing::i4_setup(), kI4.ikm(xi, X), "validation", kNoise));
  Eigen::VectorXd centre(4);
  centre << 0.75, 0.0, -0.6, 0.0;
  for (int a = 0; a < 4; ++a)
    for (double offset : {-0.15, 0.15})
      for (const Eigen::VectorXd& q : locked_actuator_set(kI4, testing::i4_truth(), centre, a, offset, 10))
        samples.push_back(observe(kI4, xi, testing::i4_setup(), q, locked_set_name(a + 1), kNoise));
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k].image = fmt::format("img{:03}", k);
  for (Sample& s : samples) add_noise(s, kNoise, rng);
  return samples;
}

}  // namespace

TEST_CASE("A method refuses a mechanism it does not support, naming both", "[methods]") {
  const auto legs4 = load_method(loader(), "legs4");
  CHECK(legs4->name() == "legs4");
  CHECK_FALSE(legs4->gives_covariance());
  CHECK(legs4->supports(kI4));
  const gough::GoughModel gough;
  CHECK_FALSE(legs4->supports(gough));
  const std::string m = error_of([&] { legs4->check_supports(gough); });
  CHECK_THAT(m, Catch::Contains("'legs4'") && Catch::Contains("'gough'") && Catch::Contains("i4"));
  // Running it anyway is refused the same way, before it reads any sample.
  CHECK_THAT(error_of([&] { (void)legs4->run(gough, gough.nominal(), {}); }),
             Catch::Contains("'legs4'") && Catch::Contains("'gough'"));
  // An error-term mixture supports every mechanism and gives a covariance.
  const auto joint = load_method(loader(), "joint");
  CHECK(joint->supports(gough));
  CHECK(joint->gives_covariance());
  CHECK(joint->pose_sets().empty());
  // Only the method plugins that support a mechanism are listed for it.
  CHECK(method_plugins_for(loader(), gough).empty());
  const auto for_i4 = method_plugins_for(loader(), kI4);
  REQUIRE(for_i4.size() == 1);
  CHECK(for_i4.front()->name() == "legs4");
}

TEST_CASE("Every method, through the one interface, recovers the I4's truth", "[methods][calibrate]") {
  const std::vector<Sample> samples = full_session(21);
  const ParameterSet& truth = testing::i4_truth();
  for (const std::string name : {"jacobian", "ikm", "legs", "joint", "legs4"}) {
    INFO("method " << name);
    const auto method = load_method(loader(), name);
    const MethodResult r = method->run(kI4, kI4.nominal(), samples);
    CHECK(r.has_covariance() == method->gives_covariance());
    CHECK(r.poses == 20);
    REQUIRE_FALSE(r.estimated.empty());
    if (r.has_covariance()) {
      // Every identified combination within 4 of its reported standard deviations.
      for (const auto& c : r.identification->combinations) {
        double true_value = 0;
        for (const auto& [p, coefficient] : c.combination.terms) true_value += coefficient * truth.value(p);
        INFO(c.combination.text() << " = " << c.value << " +- " << c.sd << ", true " << true_value);
        CHECK(c.sd > 0);
        CHECK(std::abs(c.value - true_value) < 4 * c.sd);
      }
    } else {
      // No sd to compare with: the paper's combinations to the millimetre
      // (docs/identification.md: legs4 errors are 1-3 mm at this noise).
      const Eigen::Vector4d e = testing::i4_combinations(r.geometry) - testing::i4_combinations(truth);
      INFO("errors " << e.transpose());
      CHECK(e.cwiseAbs().maxCoeff() < 5e-3);
      CHECK_FALSE(r.diagnostics.empty());
    }
    // Parameters it did not estimate keep their nominal values.
    for (const auto& info : kI4.parameter_info())
      if (std::find(r.estimated.begin(), r.estimated.end(), info.name) == r.estimated.end())
        CHECK(r.geometry.value(info.name) == kI4.nominal().value(info.name));
  }
}

TEST_CASE("The session makes the locked sets because a method asks for them", "[methods]") {
  SessionSpec spec;
  spec.model = std::make_shared<i4::I4Model>();
  spec.nominal = spec.truth = spec.model->nominal();
  spec.counts = PoseCounts{0, 0, 4, 0, 0, 3};
  const auto count_locked = [&] {
    int n = 0;
    for (const Sample& s : session_joints(spec)) n += s.set.starts_with("locked_");
    return n;
  };
  CHECK(count_locked() == 0);  // no method asked
  add_method_pose_sets(spec, *load_method(loader(), "jacobian"), "here");
  CHECK(count_locked() == 0);
  add_method_pose_sets(spec, *load_method(loader(), "legs4"), "here");
  CHECK(count_locked() == 4 * 2 * 3);  // four actuators, two locked values, 3 poses each
  spec.counts.locked = 1;
  CHECK_THAT(error_of([&] { add_method_pose_sets(spec, *load_method(loader(), "legs4"), "here"); }),
             Catch::Contains("here: method 'legs4' needs the locked sets"));
}

TEST_CASE("The kernels' Jacobian declarations agree with their kinematics", "[methods][generality]") {
  // What the jacobian term used to find out numerically, now declared: J from directions
  // where the kernel writes it so, rows equal to leg lines where they are, and x_B from
  // the camera pose where equal displacements do not move along x_B.
  const gough::GoughModel gough;
  const h4::H4Model h4;
  const std::vector<const MechanismModel*> models = {&kI4, &h4, &gough};
  for (const MechanismModel* model : models) {
    INFO("mechanism " << model->name());
    const Eigen::VectorXd xi = model->nominal().values();
    CHECK((model->leg_jacobian() == LegJacobian::kFromDirections) == model->has_jacobian_from_directions());
    CHECK((model->leg_jacobian() == LegJacobian::kRowsAreLegLines) == jacobian_rows_are_leg_lines(*model, xi));
    if (model->leg_jacobian() != LegJacobian::kFromDirections) continue;
    // The board's travel in R_B under equal actuator displacements, at the box centre.
    const PoseBox box = model->workspace_box();
    const Eigen::VectorXd centre = (box.lower + box.upper) / 2;
    Eigen::MatrixXd dtwist_dX;
    model->end_effector(xi, centre, &dtwist_dX);
    const Eigen::VectorXd dX = model->jacobian(xi, centre).colPivHouseholderQr().solve(
        Eigen::VectorXd::Ones(model->num_actuators()));
    const Eigen::Vector3d travel_B = (dtwist_dX.topRows<3>() * dX).normalized();
    if (model->base_axis_x() == BaseAxisX::kEqualDisplacements) {
      CHECK(std::abs(travel_B.x()) > 0.99);
    } else {
      CHECK(std::abs(travel_B.z()) > 0.99);
    }
  }
  CHECK(kI4.base_axis_x() == BaseAxisX::kEqualDisplacements);
  CHECK(h4.base_axis_x() == BaseAxisX::kCameraPose);
  CHECK(gough.leg_jacobian() == LegJacobian::kRowsAreLegLines);
}
