// The runtime interface of a mechanism model: what identifiers, observers and
// the command line see. Double only; exact derivatives are returned as matrices.
// Mechanisms do not implement it by hand: they write a templated kernel and wrap
// it in KernelModel (kernel_model.hpp), which provides the derivatives.
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pmcal/core/parameters.hpp"
#include "pmcal/core/plugin_object.hpp"
#include "pmcal/core/urdf_geometry.hpp"

namespace pmcal {

/// One rod of a leg: a cylinder between two joint centres, both in the base frame R_B.
/// A parallelogram leg is two rods with the same `leg`.
struct Rod {
  int leg = 0;            ///< 0-based index of the leg (and of its actuator)
  Eigen::Vector3d A;      ///< base-side joint centre, in R_B
  Eigen::Vector3d B;      ///< platform-side joint centre, in R_B
  double radius = 0.0;    ///< cylinder radius
};

/// Exact derivatives of a rod's two ends; rows 0-2 are A, rows 3-5 are B.
struct RodJacobians {
  Eigen::MatrixXd dAB_dxi;  ///< 6 x num_parameters
  Eigen::MatrixXd dAB_dX;   ///< 6 x pose_dim
};

/// An axis-aligned box of pose coordinates: where a user would command the robot.
/// Not every pose of the box need be reachable; ikm() says which are.
struct PoseBox {
  Eigen::VectorXd lower, upper;
};

/// How the inverse-kinematic Jacobian J relates to the legs' observed lines: what the
/// Jacobian method (Renaud et al. 2004, eq. 8) measures J from.
enum class LegJacobian {
  kNone,             ///< neither: the Jacobian method does not apply
  kFromDirections,   ///< J written from one direction per leg (jacobian_from_directions; I4 eq. 4)
  kRowsAreLegLines,  ///< row i is leg i's Pluecker line (u_i, (B_i - p_BE) x u_i) in twist coordinates
};

/// Where the base frame's x_B comes from for a Jacobian written from directions
/// (section III.B.1; z_B is always the board's rotation axis over the rotation set).
enum class BaseAxisX {
  kEqualDisplacements,  ///< the board's travel under equal actuator displacements (the I4)
  kCameraPose,          ///< the camera pose located from the board poses (the H4, whose
                        ///< equal displacements run along z_B)
};

/// Kinematic model of a parallel mechanism with n actuators and an m-coordinate pose X.
///
/// All functions take the geometry xi (ParameterSet::values(), in parameter_info()
/// order). Poses a leg cannot reach throw WorkspaceError; wrong sizes or non-finite
/// inputs throw InputError. Derivative outputs are filled when non-null. The
/// actuators' strokes are not checked here: they are part of the geometry
/// (ParameterSet::strokes()), checked by check_strokes() where one is at hand.
class MechanismModel : public PluginObject {
 public:
  ~MechanismModel() override;

  virtual const std::string& name() const = 0;
  virtual int num_actuators() const = 0;
  virtual int pose_dim() const = 0;
  virtual const std::vector<std::string>& pose_names() const = 0;
  virtual const std::vector<ParameterInfo>& parameter_info() const = 0;
  virtual PoseBox workspace_box() const = 0;
  /// The kernel's default actuator strokes [lower, upper] (+-inf where unlimited),
  /// which nominal() carries; a geometry file may change them.
  virtual PoseBox joint_limits() const = 0;

  /// Inverse kinematics q = IKM(xi, X); dq_dxi is n x p. dq_dX (n x m) is the IKM's
  /// own derivative, by automatic differentiation: what jacobian() must equal
  /// (pmcal/core/testing/check_mechanism.hpp checks it).
  virtual Eigen::VectorXd ikm(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                              Eigen::MatrixXd* dq_dxi = nullptr,
                              Eigen::MatrixXd* dq_dX = nullptr) const = 0;

  /// Direct kinematics X = DKM(xi, q): closed form where the mechanism has one,
  /// otherwise Newton from `X_seed` (the workspace centre if null). dX_dxi is m x p,
  /// from the implicit function theorem at the solution.
  virtual Eigen::VectorXd dkm(const Eigen::VectorXd& xi, const Eigen::VectorXd& q,
                              const Eigen::VectorXd* X_seed = nullptr,
                              Eigen::MatrixXd* dX_dxi = nullptr) const = 0;

  /// Inverse-kinematic Jacobian J = dq/dX (n x m) at pose X. Its derivatives are
  /// given for vec(J) in row-major order (entry (i, j) is row i * m + j):
  /// dJ_dxi is (n m) x p, dJ_dX is (n m) x m.
  virtual Eigen::MatrixXd jacobian(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                                   Eigen::MatrixXd* dJ_dxi = nullptr,
                                   Eigen::MatrixXd* dJ_dX = nullptr) const = 0;

  /// The rods of every leg at pose X, with their ends' derivatives.
  virtual std::vector<Rod> legs(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                                std::vector<RodJacobians>* jacobians = nullptr) const = 0;

  /// X_BE: pose of the end-effector frame E in the base frame B.
  /// dtwist_dX (6 x m) and dtwist_dxi (6 x p) are the derivatives of its twist
  /// (dp, dw) for the perturbation p <- p + dp, R <- exp([dw]x) R.
  virtual Eigen::Isometry3d end_effector(const Eigen::VectorXd& xi, const Eigen::VectorXd& X,
                                         Eigen::MatrixXd* dtwist_dX = nullptr,
                                         Eigen::MatrixXd* dtwist_dxi = nullptr) const = 0;

  /// X from the end-effector frame X_BE (the inverse of end_effector()), for
  /// measured frames: components the model cannot produce (an I4's tilt) are
  /// dropped. dX_dtwist is m x 6 for the perturbation p <- p + dp, R <- exp([dw]x) R
  /// of X_BE, twist (dp, dw); dX_dxi is m x p.
  virtual Eigen::VectorXd pose_from_end_effector(const Eigen::VectorXd& xi,
                                                 const Eigen::Isometry3d& X_BE,
                                                 Eigen::MatrixXd* dX_dtwist = nullptr,
                                                 Eigen::MatrixXd* dX_dxi = nullptr) const = 0;

  /// Period of each pose coordinate (0 if not periodic): a full end-effector turn
  /// (for the I4, 2 pi r_pinion in T). A frame gives X only up to these periods;
  /// the joint values choose the turn. dperiod_dxi is m x p.
  virtual Eigen::VectorXd pose_periods(const Eigen::VectorXd& xi,
                                       Eigen::MatrixXd* dperiod_dxi = nullptr) const = 0;

  /// Whether the mechanism can write its Jacobian from measured leg directions
  /// alone (what the Jacobian method of Renaud et al. 2004 needs).
  virtual bool has_jacobian_from_directions() const = 0;
  /// What J is measured from in the Jacobian method (KernelModel: the kernel's
  /// kLegJacobian; by default kFromDirections with JacobianFromDirections, else kNone).
  virtual LegJacobian leg_jacobian() const = 0;
  /// With kFromDirections: the pose sets that give x_B (KernelModel: the kernel's
  /// kBaseAxisX; by default kEqualDisplacements, the paper's step 1).
  virtual BaseAxisX base_axis_x() const = 0;
  /// J from one unit direction u_i per leg, in R_B (for the I4, eq. 4); NaN where the
  /// directions alone do not determine an entry (the H4's theta column). dJ_du is
  /// (n m) x (3 n), vec(J) row-major. Throws InputError if the mechanism cannot.
  virtual Eigen::MatrixXd jacobian_from_directions(const Eigen::VectorXd& xi,
                                                   const std::vector<Eigen::Vector3d>& u_B,
                                                   Eigen::MatrixXd* dJ_du = nullptr) const = 0;

  /// Whether the mechanism describes how its geometry maps onto a URDF (docs/urdf.md).
  /// If it does not, the two functions below throw Error saying so.
  virtual bool describes_urdf() const = 0;
  /// The URDF description of geometry xi drawn at pose X (X only moves the parts in E).
  virtual UrdfGeometry urdf_geometry(const Eigen::VectorXd& xi, const Eigen::VectorXd& X) const = 0;
  /// The geometry a URDF description stands for, each parameter read from one place:
  /// the inverse of urdf_geometry. It does not check that the rest of the description
  /// agrees; import_urdf (pmcal/urdf/urdf.hpp) does, by describing the result again.
  virtual Eigen::VectorXd geometry_from_urdf(const UrdfGeometry& urdf) const = 0;

  /// Groups of rods (indices into legs()) that stay parallel at every pose and geometry,
  /// e.g. the two rods of a parallelogram leg: their image axes meet at the vanishing point
  /// of their common direction (KernelModel: the kernel's ParallelRodGroups(); none by default).
  virtual std::vector<std::vector<int>> parallel_rod_groups() const { return {}; }

  /// The nominal geometry, with the default fixed/free flags and strokes.
  ParameterSet nominal() const {
    const PoseBox limits = joint_limits();
    return ParameterSet(name(), parameter_info(), Strokes{limits.lower, limits.upper});
  }
};

/// Throws WorkspaceError naming the joint, its value and its stroke when a joint of q
/// lies outside `strokes` (a geometry's); `X`, when given, is the pose q is for.
void check_strokes(const MechanismModel& model, const Strokes& strokes, const Eigen::VectorXd& q,
                   const Eigen::VectorXd* X = nullptr);

/// q = IKM(geometry, X), every joint inside the geometry's strokes (else WorkspaceError).
Eigen::VectorXd ikm_within_strokes(const MechanismModel& model, const ParameterSet& geometry,
                                   const Eigen::VectorXd& X);

/// `count` poses drawn uniformly from the workspace box, keeping only those the
/// IKM of `geometry` reaches with every joint inside the geometry's strokes.
std::vector<Eigen::VectorXd> sample_workspace(const MechanismModel& model,
                                              const ParameterSet& geometry, int count,
                                              std::mt19937_64& rng);

}  // namespace pmcal
