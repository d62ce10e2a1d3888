// The Jacobian method's term (eq. 8). For mechanisms that write J from leg
// directions (the I4, eq. 4; the H4): base axes from the board (step 1), then the
// measured Jacobians of the identification samples. For mechanisms whose J rows
// are their legs' lines (a Gough-Stewart platform): each observed line is a row.
#include "pmcal/core/error.hpp"
#include "pmcal/identification/error_term.hpp"
#include "pmcal/identification/jacobian_method.hpp"

namespace {

class JacobianTerm final : public pmcal::ErrorTerm {
 public:
  std::string name() const override { return "jacobian"; }
  bool uses_boards() const override { return false; }  // only those of the base-axes sets
  bool uses_legs() const override { return true; }
  std::vector<pmcal::ResidualBlock> blocks(const pmcal::TermContext& c,
                                           const std::vector<const pmcal::Sample*>& samples) const override {
    using namespace pmcal;
    if (c.model.has_jacobian_from_directions()) {
      // Equal actuator displacements move along x_B for the I4, along z_B for the H4;
      // then x_B comes from the camera pose estimated with the start geometry.
      const PoseBox box = c.model.workspace_box();
      const Eigen::VectorXd centre = (box.lower + box.upper) / 2;
      Eigen::MatrixXd dtwist_dX;
      c.model.end_effector(c.xi, centre, &dtwist_dX);
      const Eigen::VectorXd dX = c.model.jacobian(c.xi, centre).colPivHouseholderQr().solve(
          Eigen::VectorXd::Ones(c.model.num_actuators()));
      const Eigen::Vector3d travel_B = dtwist_dX.topRows<3>() * dX;
      const Eigen::Matrix3d R_CB = c.unknowns.reference.X_CB.linear();
      const bool along_z = std::abs(travel_B.normalized().z()) > 0.99;
      int boards = 0;
      for (const Sample* s : samples) boards += s->board.has_value();
      PMCAL_THROW_UNLESS(!along_z || boards >= 3, InputError,
                         "the Jacobian method on '{}' takes x_B from the camera pose, which needs at "
                         "least 3 board poses in the identification set, found {}",
                         c.model.name(), boards);
      BaseAxes axes = estimate_base_axes(c.model, c.xi, select(c.all, sets::kBaseRotation),
                                         select(c.all, sets::kBaseTranslation),
                                         c.model.pose_dim() - 1, along_z ? &R_CB : nullptr);
      // The axes measured from the board sets (I4) are noisy too: refined with the geometry,
      // as the camera-rotation unknowns, their noise enters the sd. Held at the board sets'
      // estimate, the I4's trial 0 of the default experiment was 10 sd off on S - q02/2 (1.4
      // mm, its sd 0.14 mm); refined, within 0.4 sd (sd 0.6 mm).
      axes.refine = true;
      return jacobian_blocks(c.model, measure_jacobians(c.model, c.xi, axes, samples));
    }
    PMCAL_THROW_UNLESS(jacobian_rows_are_leg_lines(c.model, c.xi), InputError,
                       "the Jacobian method needs the Jacobian from the legs: mechanism '{}' neither "
                       "writes it from leg directions (JacobianFromDirections) nor has rows equal to "
                       "its legs' lines",
                       c.model.name());
    return line_jacobian_blocks(c.model, c.xi, c.unknowns, samples);
  }
};

}  // namespace

PMCAL_IDENTIFIER_PLUGIN(JacobianTerm, "jacobian", "1.0.0",
                        "Jacobian matrix from leg lines (Renaud et al. 2004, eq. 8; Pluecker rows for Gough-Stewart)")
