// The four-step legs-only calibration of the I4 (Renaud et al. 2004, IV.A.2) on
// simulated sessions: noise-free recovery, noisy accuracy, input errors.
#include <cstdio>
#include <random>

#include "h4_kernel.hpp"
#include "i4_scenario.hpp"
#include "pmcal/core/error.hpp"
#include "legs_four_step.hpp"
#include "pmcal_catch.hpp"

using Eigen::VectorXd;
using namespace pmcal;

namespace {

const i4::I4Model kModel;
const std::vector<std::string> kSeven = {"H", "q02", "q03", "q04", "S", "D", "L"};

VectorXd centre() {
  VectorXd X(4);
  X << 0.75, 0.0, -0.6, 0.0;
  return X;
}

/// Step-1 sets (each actuator locked at two values, `per_value` poses each) and
/// `poses` identification poses, observed on `truth` by the paper's camera.
std::vector<Sample> session(const ParameterSet& truth, int per_value, int poses, std::uint64_t seed,
                            const NoiseLevels& noise = {}) {
  const Setup setup = testing::i4_setup();
  const VectorXd xi = truth.values();
  std::vector<Sample> samples;
  for (int a = 0; a < 4; ++a)
    for (const double offset : {-0.15, 0.15})
      for (const VectorXd& q : locked_actuator_set(kModel, truth, centre(), a, offset, per_value))
        samples.push_back(observe(kModel, xi, setup, q, locked_set_name(a + 1), noise));
  std::mt19937_64 rng(seed);
  for (const VectorXd& X : sample_workspace(kModel, truth, poses, rng))
    samples.push_back(
        observe(kModel, xi, setup, kModel.ikm(xi, X), std::string(sets::kIdentification), noise));
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k].image = std::to_string(k);
  std::mt19937_64 noise_rng(seed + 1);
  for (Sample& s : samples) add_noise(s, noise, noise_rng);
  return samples;
}

std::vector<Sample> without(std::vector<Sample> samples, const std::string& set) {
  std::erase_if(samples, [&](const Sample& s) { return s.set == set; });
  return samples;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("locked_actuator_set holds the actuator and moves the legs", "[legs_four_step]") {
  const VectorXd xi = testing::i4_truth().values();
  const double q_lock = kModel.ikm(xi, centre())[2] + 0.1;
  const auto joints = locked_actuator_set(kModel, testing::i4_truth(), centre(), 2, 0.1, 8);
  REQUIRE(joints.size() == 8);
  for (const VectorXd& q : joints) {
    CHECK(q[2] == q_lock);
    // The joint vector is a reachable configuration: IKM(DKM(q)) = q.
    CHECK((kModel.ikm(xi, kModel.dkm(xi, q)) - q).cwiseAbs().maxCoeff() < 1e-12);
  }
  CHECK((joints[0] - joints[2]).cwiseAbs().maxCoeff() > 0.01);
}

TEST_CASE("noise-free legs recover the seven parameters and the base axes", "[legs_four_step]") {
  const ParameterSet truth = testing::i4_truth();
  const std::vector<Sample> samples = session(truth, 5, 20, 7);
  const FourStepResult r = legs_four_step(kModel, kModel.nominal(), samples);
  std::printf("four-step legs, noise-free: errors (m)");
  for (const std::string& name : kSeven) {
    INFO(name << ": identified " << r.geometry.value(name) << ", true " << truth.value(name)
              << ", nominal " << kModel.nominal().value(name));
    std::printf(" %s %.1e", name.c_str(), r.geometry.value(name) - truth.value(name));
    CHECK(std::abs(r.geometry.value(name) - truth.value(name)) < 1e-9);
  }
  std::printf("; x_B %.1e\n", (r.x_B_C - testing::i4_setup().X_CB.linear().col(0)).norm());
  // The true geometry differs from the nominal one by millimetres, so this is a real test.
  CHECK(std::abs(truth.value("L") - kModel.nominal().value("L")) > 1e-3);
  const Eigen::Matrix3d R_CB = testing::i4_setup().X_CB.linear();
  CHECK((r.x_B_C - R_CB.col(0)).norm() < 1e-9);
  CHECK((r.y_B_C - R_CB.col(1)).norm() < 1e-9);
  CHECK((r.z_B_C - R_CB.col(2)).norm() < 1e-9);
  // A_1 at q = 0 is (0, -H, 0) in R_B.
  const Eigen::Vector3d A1_C = testing::i4_setup().X_CB * Eigen::Vector3d(0, -truth.value("H"), 0);
  CHECK((r.A0_C[0] - A1_C).norm() < 1e-9);
  CHECK(r.joint_residual < 1e-9);
  CHECK(r.dot_residual < 1e-12);
  CHECK(r.L_residual < 1e-12);
  CHECK(r.identification_poses == 20);
  // Untouched parameters stay nominal.
  CHECK(r.geometry.value("r_pinion") == kModel.nominal().value("r_pinion"));
}

TEST_CASE("noisy legs give the parameters within millimetres", "[legs_four_step]") {
  const ParameterSet truth = testing::i4_truth();
  NoiseLevels noise;
  noise.leg_direction = 1e-3;
  noise.leg_moment = 1e-3;
  // 20 poses per locked value (checked) and the paper's 5 (reported only).
  double worst = 0, worst_axis = 0;
  for (const int per_value : {20, 5})
    for (const std::uint64_t seed : {11u, 12u, 13u}) {
      const std::vector<Sample> samples = session(truth, per_value, 20, seed, noise);
      const FourStepResult r = legs_four_step(kModel, kModel.nominal(), samples);
      std::printf(
          "four-step legs, noise 1e-3 rad / 1e-3 m, %d poses per locked value, seed %d: errors "
          "(mm)",
          per_value, static_cast<int>(seed));
      for (const std::string& name : kSeven) {
        const double e = r.geometry.value(name) - truth.value(name);
        std::printf(" %s %+.3f", name.c_str(), 1e3 * e);
        if (per_value == 20) worst = std::max(worst, std::abs(e));
      }
      const double axis =
          std::acos(std::min(1.0, r.x_B_C.dot(testing::i4_setup().X_CB.linear().col(0))));
      if (per_value == 20) worst_axis = std::max(worst_axis, axis);
      std::printf("; x_B %.3f mrad; joint rms %.3f mm, L residual %.3g m^2\n", 1e3 * axis,
                  1e3 * r.joint_residual, r.L_residual);
      CHECK(r.joint_residual < 5e-3);
    }
  CHECK(worst < 5e-3);
  CHECK(worst_axis < 5e-3);
}

TEST_CASE("the four-step legs method reports what its input lacks", "[legs_four_step]") {
  const ParameterSet truth = testing::i4_truth();
  const std::vector<Sample> samples = session(truth, 3, 5, 3);

  SECTION("a missing locked set") {
    const std::string m =
        error_of([&] { legs_four_step(kModel, kModel.nominal(), without(samples, "locked_3")); });
    INFO(m);
    CHECK(m.find("'locked_3'") != std::string::npos);
    CHECK(m.find("missing") != std::string::npos);
  }
  SECTION("a single locked value") {
    std::vector<Sample> one = samples;
    const double q_first = select(samples, "locked_2").front()->q[1];
    std::erase_if(one, [&](const Sample& s) { return s.set == "locked_2" && s.q[1] != q_first; });
    const std::string m = error_of([&] { legs_four_step(kModel, kModel.nominal(), one); });
    INFO(m);
    CHECK(m.find("'locked_2'") != std::string::npos);
    CHECK(m.find("single value") != std::string::npos);
  }
  SECTION("a locked value with a single pose") {
    std::vector<Sample> few = samples;
    const double q_first = select(samples, "locked_4").front()->q[3];
    bool kept = false;
    std::erase_if(few, [&](const Sample& s) {
      if (s.set != "locked_4" || s.q[3] != q_first) return false;
      if (!kept) return !(kept = true);
      return true;
    });
    const std::string m = error_of([&] { legs_four_step(kModel, kModel.nominal(), few); });
    INFO(m);
    CHECK(m.find("'locked_4'") != std::string::npos);
    CHECK(m.find("at least 2 poses") != std::string::npos);
  }
  SECTION("parallel lines") {
    std::vector<Sample> parallel = samples;
    // Every pose of one locked value sees the same rod directions: pure translations along u.
    const Sample* first = select(samples, "locked_1").front();
    for (Sample& s : parallel)
      if (s.set == "locked_1" && s.q[0] == first->q[0]) {
        for (std::size_t k = 0; k < s.rods.size(); ++k) {
          s.rods[k].u_C = first->rods[k].u_C;
          const Eigen::Vector3d p =
              first->rods[k].u_C.cross(*first->rods[k].m_C) +
              Eigen::Vector3d(0.01, 0.02, 0.0) * static_cast<double>(&s - parallel.data());
          s.rods[k].m_C = p.cross(s.rods[k].u_C);
        }
      }
    const std::string m = error_of([&] { legs_four_step(kModel, kModel.nominal(), parallel); });
    INFO(m);
    CHECK(m.find("'locked_1'") != std::string::npos);
    CHECK(m.find("parallel") != std::string::npos);
  }
  SECTION("lines without position") {
    std::vector<Sample> no_moment = samples;
    for (Sample& s : no_moment)
      for (RodObservation& rod : s.rods) rod.m_C.reset();
    const std::string m = error_of([&] { legs_four_step(kModel, kModel.nominal(), no_moment); });
    INFO(m);
    CHECK(m.find("moment") != std::string::npos);
  }
  SECTION("too few identification poses") {
    const std::string m = error_of(
        [&] { legs_four_step(kModel, kModel.nominal(), without(samples, "identification")); });
    INFO(m);
    CHECK(m.find("'identification'") != std::string::npos);
  }
  SECTION("another mechanism") {
    const h4::H4Model h4;
    const std::string m = error_of([&] { legs_four_step(h4, h4.nominal(), samples); });
    INFO(m);
    CHECK(m.find("I4 only") != std::string::npos);
    CHECK(m.find("'h4'") != std::string::npos);
  }
}
