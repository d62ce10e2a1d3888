// The legs term: each rod's axis line against the model's.
#include "pmcal/identification/error_term.hpp"

namespace {

class LegsTerm final : public pmcal::ErrorTerm {
 public:
  std::string name() const override { return "legs"; }
  bool uses_boards() const override { return false; }
  bool uses_legs() const override { return true; }
  std::vector<pmcal::ResidualBlock> blocks(const pmcal::TermContext& c,
                                           const std::vector<const pmcal::Sample*>& samples) const override {
    return pmcal::leg_blocks(c.model, c.unknowns, samples);
  }
};

}  // namespace

PMCAL_IDENTIFIER_PLUGIN(LegsTerm, "legs", "1.0.0", "Leg observation: rod axis lines in the camera frame")
