// check_mechanism and `pmcal check`: the built-in kernels pass, and kernels with
// one deliberate mistake (broken_kernels/) fail, the failure naming the function,
// the entry and the pose.
#include <algorithm>

#include "broken_kernels/broken_kernels.hpp"
#include "builtin_kernels.hpp"
#include "cli_helpers.hpp"
#include "pmcal/core/testing/check_mechanism.hpp"
#include "pmcal_catch.hpp"

using Catch::Contains;
using pmcal::testing::CheckResult;
using pmcal::testing::MechanismCheckReport;

namespace {

MechanismCheckReport check(const pmcal::MechanismModel& model, int poses = 10) {
  pmcal::testing::CheckOptions options;
  options.poses = poses;
  return pmcal::testing::check_mechanism(model, model.nominal().values(), options);
}

const CheckResult& result(const MechanismCheckReport& report, const std::string& name) {
  const auto it = std::find_if(report.checks.begin(), report.checks.end(),
                               [&](const CheckResult& r) { return r.name == name; });
  REQUIRE(it != report.checks.end());
  return *it;
}

std::vector<std::string> failed(const MechanismCheckReport& report) {
  std::vector<std::string> names;
  for (const CheckResult& r : report.checks)
    if (!r.passed()) names.push_back(r.name);
  return names;
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("the built-in kernels pass every check", "[check]",
                        pmcal::testing::BuiltinModels) {
  const TestType model;
  const MechanismCheckReport report = check(model, 20);
  INFO(report.summary());
  CHECK(report.passed());
  CHECK(report.poses.size() == 20);
  // The checks every kernel has ran on every pose and compared something.
  for (const char* name :
       {"jacobian = IKM's automatic dq/dX", "dkm(ikm(X)) = X", "ikm: dq/dxi", "jacobian: dJ/dxi",
        "legs: d(A,B)/dX", "end_effector: dtwist/dxi", "legs: A moved by its own actuator only"}) {
    INFO(name);
    CHECK(result(report, name).poses == 20);
    CHECK(result(report, name).compared > 0);
  }
  CHECK(result(report, "geometry_from_urdf(urdf_geometry(xi)) = xi").applicable);
  CHECK(result(report, "jacobian_from_directions = jacobian").applicable ==
        model.has_jacobian_from_directions());
}

TEST_CASE("a kernel with one wrong Jacobian entry fails, naming the entry and the pose",
          "[check]") {
  const pmcal::KernelModel<pmcal::testing::WrongJacobianKernel> model;
  const MechanismCheckReport report = check(model);
  INFO(report.summary());
  CHECK_FALSE(report.passed());
  const CheckResult& J = result(report, "jacobian = IKM's automatic dq/dX");
  CHECK(J.failure_count == 10);  // one entry, every pose
  REQUIRE_FALSE(J.failures.empty());
  CHECK_THAT(J.failures[0],
             Contains("J(2,3) = dq2/dZ") && Contains("at pose (X=") && Contains("tolerance"));
  // A wrong J ~1 % off: the error is far above the tolerance.
  CHECK(J.worst_error > 1e-4);
  CHECK(J.worst_error > 1e4 * J.worst_tolerance);
  // The DKM's dX/dxi comes from J (implicit function theorem): central differences catch it.
  CHECK_FALSE(result(report, "dkm: dX/dxi").passed());
  // The rest of the kernel is the I4's and passes.
  CHECK(result(report, "legs: d(A,B)/dX").passed());
  CHECK(result(report, "legs: A moved by its own actuator only").passed());
  CHECK(result(report, "dkm(ikm(X)) = X").passed());
}

TEST_CASE("a kernel whose rods disagree with the IKM fails, naming the rod", "[check]") {
  const pmcal::KernelModel<pmcal::testing::WrongLegsKernel> model;
  const MechanismCheckReport report = check(model);
  INFO(report.summary());
  const CheckResult& A = result(report, "legs: A moved by its own actuator only");
  CHECK(A.failure_count == 20);  // rods 3 and 4, every pose
  REQUIRE_FALSE(A.failures.empty());
  CHECK_THAT(A.failures[0], Contains("rod 3 (leg 2)") && Contains("other than through q2"));
  CHECK_FALSE(result(report, "legs: rod lengths constant or following the actuator").passed());
  CHECK(result(report, "jacobian = IKM's automatic dq/dX").passed());
  CHECK(result(report, "legs: B fixed on the platform").passed());
}

TEST_CASE("a workspace the kernel cannot reach is reported, not thrown", "[check]") {
  const pmcal::KernelModel<pmcal::testing::UnreachableKernel> model;
  MechanismCheckReport report;
  REQUIRE_NOTHROW(report = check(model));
  CHECK_FALSE(report.passed());
  CHECK(report.poses.empty());
  REQUIRE(report.checks.size() == 1);
  REQUIRE(report.checks[0].failures.size() == 1);
  CHECK_THAT(report.checks[0].failures[0], Contains("only 0 of 10 sampled poses"));
}

TEST_CASE("the same seed gives the same poses, another seed others", "[check]") {
  const pmcal::h4::H4Model model;
  pmcal::testing::CheckOptions options;
  options.poses = 3;
  const auto a = pmcal::testing::check_mechanism(model, model.nominal().values(), options);
  const auto b = pmcal::testing::check_mechanism(model, model.nominal().values(), options);
  options.seed = 2;
  const auto c = pmcal::testing::check_mechanism(model, model.nominal().values(), options);
  CHECK(a.poses == b.poses);
  CHECK(a.poses != c.poses);
}

TEST_CASE("pmcal check exits 0 on the built-ins and non-zero on a broken plugin", "[check][cli]") {
  const auto dir = pmcal::testing::scratch_dir("check");
  for (const char* mechanism : {"i4", "gough", "h4"}) {
    const pmcal::testing::Run ok =
        pmcal::testing::run_pmcal_in(dir, fmt::format("check {} --poses 5", mechanism));
    INFO(ok.out << ok.err);
    CHECK(ok.exit_code == 0);
    CHECK_THAT(ok.out, Contains("ok   jacobian = IKM's automatic dq/dX") && Contains("worst"));
  }
  const std::string plugins = fmt::format("--plugin-dir '{}'", PMCAL_TEST_BROKEN_KERNEL_DIR);
  const pmcal::testing::Run bad =
      pmcal::testing::run_pmcal_in(dir, plugins + " check wrong_jacobian --poses 5");
  INFO(bad.out << bad.err);
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.out,
             Contains("FAIL jacobian = IKM's automatic dq/dX") && Contains("J(2,3) = dq2/dZ"));
  CHECK_THAT(bad.err,
             Contains("'wrong_jacobian' fails") && Contains("jacobian = IKM's automatic dq/dX"));

  const pmcal::testing::Run legs =
      pmcal::testing::run_pmcal_in(dir, plugins + " check wrong_legs --poses 5 --json");
  INFO(legs.out << legs.err);
  CHECK(legs.exit_code == 2);
  CHECK_THAT(legs.out, Contains("\"passed\": false") && Contains("rod 3 (leg 2)"));
}
