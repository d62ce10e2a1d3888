// The Jacobian method's term (eq. 8), as the mechanism declares its Jacobian
// (MechanismModel::leg_jacobian, base_axis_x):
// - from leg directions (the I4, eq. 4; the H4): base axes from the board (step 1),
//   x_B from equal actuator displacements or from the camera pose, then the
//   measured Jacobians of the identification samples;
// - rows equal to the legs' lines (a Gough-Stewart platform): each observed line is a row.
#include "pmcal/core/error.hpp"
#include "pmcal/identification/error_term.hpp"
#include "pmcal/identification/jacobian_method.hpp"

namespace {

using namespace pmcal;

std::vector<ResidualBlock> direction_blocks(const TermContext& c,
                                            const std::vector<const Sample*>& samples) {
  const bool from_camera = c.model.base_axis_x() == BaseAxisX::kCameraPose;
  const Eigen::Matrix3d R_CB = c.unknowns.reference.X_CB.linear();
  int boards = 0;
  for (const Sample* s : samples) boards += s->board.has_value();
  PMCAL_THROW_UNLESS(!from_camera || boards >= 3, InputError,
                     "the Jacobian method on '{}' takes x_B from the camera pose, which needs at "
                     "least 3 board poses in the identification set, found {}",
                     c.model.name(), boards);
  BaseAxes axes = estimate_base_axes(c.model, c.xi, select(c.all, sets::kBaseRotation),
                                     select(c.all, sets::kBaseTranslation), c.model.pose_dim() - 1,
                                     from_camera ? &R_CB : nullptr);
  // The axes measured from the board sets (I4) are noisy too: refined with the geometry,
  // as the camera-rotation unknowns, their noise enters the sd. Held at the board sets'
  // estimate, the I4's trial 0 of the default experiment was 10 sd off on S - q02/2 (1.4
  // mm, its sd 0.14 mm); refined, within 0.4 sd (sd 0.6 mm).
  axes.refine = true;
  return jacobian_blocks(c.model, measure_jacobians(c.model, c.xi, axes, samples));
}

/// Each measured rod is a row (its leg's line) on its own; nothing to use names why.
std::vector<ResidualBlock> line_blocks(const TermContext& c, const std::vector<const Sample*>& samples) {
  std::vector<ResidualBlock> blocks = line_jacobian_blocks(c.model, c.xi, c.unknowns, samples);
  if (!blocks.empty() || samples.empty()) return blocks;
  int rods = 0;
  for (const Sample* s : samples) rods += static_cast<int>(s->rods.size());
  throw InputError(fmt::format(
      "the Jacobian method has nothing to use in the {} image(s) of the '{}' set: {}",
      samples.size(), samples.front()->set,
      rods == 0 ? std::string("no rod was measured")
                : fmt::format("{} rods were measured, but the start geometry does not assemble "
                              "at any of their images' joint values", rods)));
}

class JacobianTerm final : public ErrorTerm {
 public:
  std::string name() const override { return "jacobian"; }
  bool uses_boards() const override { return false; }  // only those of the base-axes sets
  bool uses_legs() const override { return true; }
  std::vector<ResidualBlock> blocks(const TermContext& c,
                                    const std::vector<const Sample*>& samples) const override {
    switch (c.model.leg_jacobian()) {
      case LegJacobian::kFromDirections: return direction_blocks(c, samples);
      case LegJacobian::kRowsAreLegLines:
        // The declaration is checked: a wrong one would fit the wrong model silently.
        PMCAL_THROW_UNLESS(jacobian_rows_are_leg_lines(c.model, c.xi), InputError,
                           "mechanism '{}' declares that the rows of its Jacobian are its legs' "
                           "lines (kLegJacobian = kRowsAreLegLines), but its J differs from them",
                           c.model.name());
        return line_blocks(c, samples);
      case LegJacobian::kNone: break;
    }
    throw InputError(fmt::format(
        "the Jacobian method needs the Jacobian from the legs: mechanism '{}' declares neither "
        "kLegJacobian = kFromDirections (with JacobianFromDirections) nor kRowsAreLegLines",
        c.model.name()));
  }
};

}  // namespace

PMCAL_IDENTIFIER_PLUGIN(JacobianTerm, "jacobian", "1.0.0",
                        "Jacobian matrix from leg lines (Renaud et al. 2004, eq. 8; Pluecker rows for Gough-Stewart)")
