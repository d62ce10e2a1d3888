// The Jacobian method's term (eq. 8): base axes from the board (step 1), then the
// measured Jacobians of the identification samples.
#include "pmcal/error_term.hpp"
#include "pmcal/jacobian_method.hpp"

namespace {

class JacobianTerm final : public pmcal::ErrorTerm {
 public:
  std::string name() const override { return "jacobian"; }
  bool uses_boards() const override { return false; }  // only those of the base-axes sets
  bool uses_legs() const override { return true; }
  std::vector<pmcal::ResidualBlock> blocks(const pmcal::TermContext& c,
                                           const std::vector<const pmcal::Sample*>& samples) const override {
    using namespace pmcal;
    const BaseAxes axes = estimate_base_axes(c.model, c.xi, select(c.all, sets::kBaseRotation),
                                             select(c.all, sets::kBaseTranslation), c.model.pose_dim() - 1);
    return jacobian_blocks(c.model, measure_jacobians(c.model, c.xi, axes, samples));
  }
};

}  // namespace

PMCAL_IDENTIFIER_PLUGIN(JacobianTerm, "jacobian", "1.0.0",
                        "Jacobian matrix from leg directions and base axes (Renaud et al. 2004, eq. 8)")
