// The I4's four-step legs procedure (Renaud et al. 2004, IV.A.2) as a method
// plugin: it supports the I4 only, asks for the locked-actuator sets, and gives
// no covariance (its steps are not one least-squares fit of all the data).
#include "legs_four_step.hpp"
#include "pmcal/identification/method.hpp"

namespace {

class Legs4Method final : public pmcal::Method {
 public:
  std::string name() const override { return "legs4"; }
  std::vector<std::string> mechanisms() const override { return {"i4"}; }
  bool gives_covariance() const override { return false; }
  std::vector<std::string> pose_sets() const override {
    return {pmcal::pose_set_kinds::kLockedActuators};
  }
  pmcal::MethodResult run(const pmcal::MechanismModel& model, const pmcal::ParameterSet& nominal,
                          const std::vector<pmcal::Sample>& samples,
                          const pmcal::MethodOptions&) const override {
    check_supports(model);
    const pmcal::FourStepResult f = pmcal::legs_four_step(model, nominal, samples);
    pmcal::MethodResult r;
    r.method = name();
    r.geometry = f.geometry;
    r.estimated = {"H", "q02", "q03", "q04", "S", "D", "L"};
    r.poses = f.identification_poses;
    r.diagnostics = {{"joint_rms_m", f.joint_residual},
                     {"dot_products_rms_m2", f.dot_residual},
                     {"L_rms_m", f.L_residual},
                     {"S_sd_m", f.S_sd},
                     {"D_sd_m", f.D_sd}};
    r.summary = "the four-step legs procedure (Renaud et al. 2004, IV.A.2): no covariance";
    return r;
  }
};

}  // namespace

PMCAL_METHOD_PLUGIN(Legs4Method, "legs4", "1.0.0",
                    "The I4's four-step legs procedure (Renaud et al. 2004, IV.A.2; I4 only, locked sets)")
