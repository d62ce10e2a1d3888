// The end-effector term: inverse-kinematic residuals from board poses.
#include "pmcal/identification/error_term.hpp"

namespace {

class IkmTerm final : public pmcal::ErrorTerm {
 public:
  std::string name() const override { return "ikm"; }
  bool uses_boards() const override { return true; }
  bool uses_legs() const override { return false; }
  std::vector<pmcal::ResidualBlock> blocks(const pmcal::TermContext& c,
                                           const std::vector<const pmcal::Sample*>& samples) const override {
    return pmcal::ikm_blocks(c.model, c.xi, c.unknowns, samples);
  }
};

}  // namespace

PMCAL_IDENTIFIER_PLUGIN(IkmTerm, "ikm", "1.0.0",
                        "End-effector observation: q - IKM(X) with X from the board pose")
