// The legs observer plugin: each rod's axis line from the two limb edges of its cylinder
// image (eq. 6-7 of Renaud et al. 2004). The stages are the pmcal::legs library
// (pmcal/observers/legs/legs_observer.hpp); this is the plugin around them.
#include "pmcal/observers/legs/legs_observer.hpp"
#include "pmcal/vision/observer.hpp"

namespace {

class LegsObserver final : public pmcal::Observer {
 public:
  std::string name() const override { return "legs"; }
  bool needs_setup() const override { return true; }
  pmcal::ObserverMeasures measures() const override { return {.rod_lines = true}; }

  pmcal::ObserverReport observe(const pmcal::ObserverContext& context, const cv::Mat& grey,
                                pmcal::Sample& sample, cv::Mat* overlay) const override {
    return pmcal::legs::observe_legs(context, grey, sample, overlay);
  }
};

}  // namespace

PMCAL_OBSERVER_PLUGIN(LegsObserver, "legs", "1.0.0",
                      "Rod axis lines from the two limb edges of each cylinder (eq. 6-7)")
