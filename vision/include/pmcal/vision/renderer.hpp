// A synthetic camera: renders what a camera sees of a mechanism (its rods as shaded
// cylinders and the calibration board on the end-effector), or of a board alone, with
// ground truth. Realism presets (docs/rendering.md) add the robot's bodies, materials,
// a light with shadows, clutter and lens and sensor effects.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"

namespace pmcal {

/// How close to a real photograph a rendering is (docs/rendering.md).
enum class Realism {
  kPlain,    ///< shaded rods and board under a headlight over a smooth background
  kLab,      ///< bodies, light and shadows, mild clutter, optics and sensor effects
  kWorkshop  ///< the same, strong: dark rod sides, glare, heavy clutter, JPEG
};
/// "plain", "lab", "workshop"; InputError naming the value otherwise.
Realism parse_realism(const std::string& name);
const char* realism_name(Realism realism);

/// A rigid body of the robot drawn by the realism presets (never by plain): a box or a
/// capped cylinder, in the frame it is attached to. Bodies hide rods and cast shadows;
/// they are not observed (no ground truth of their own).
struct Body {
  enum class Shape { kBox, kCylinder };
  /// base: R_B; end_effector: R_E; rod_a / rod_b: R_B's axes at rod `rod`'s end A (which
  /// follows its actuator) or B (which follows the platform).
  enum class Frame { kBase, kEndEffector, kRodA, kRodB };
  std::string name;
  Shape shape = Shape::kBox;
  Frame frame = Frame::kBase;
  int rod = -1;                    ///< for kRodA, kRodB: index in MechanismModel::legs()
  Eigen::Isometry3d X_FS = Eigen::Isometry3d::Identity();  ///< body frame S in the frame F
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box: full extents; cylinder: (d, d, length) along z_S
  double albedo = 120.0;           ///< grey level of its paint under full light
};

struct RenderOptions {
  int supersampling = 4;       ///< samples per pixel along each axis (anti-aliasing)
  double blur_sigma_px = 0.0;  ///< Gaussian optical blur
  double noise_sd = 0.0;       ///< sensor noise, grey levels (of 255)
  std::uint64_t seed = 0;      ///< of the sensor noise
  int background = 70;         ///< mean grey level of the (textured) background
  bool draw_board = true;
  Realism realism = Realism::kPlain;  ///< plain draws exactly what it always drew
  std::vector<Body> bodies;  ///< the mechanism's bodies (bodies.yaml), drawn by lab and workshop
};

/// What a scene is made of.
struct Scene {
  const MechanismModel* model = nullptr;
  Eigen::VectorXd xi;  ///< geometry
  Eigen::VectorXd q;   ///< encoder values
  Setup setup;         ///< X_CB and X_ET
  CameraModel camera;
  BoardSpec board;
};

/// Ground truth of one rod, in the camera frame.
struct RodTruth {
  int rod = 0;
  Eigen::Vector3d A_C, B_C;  ///< axis end points (base side, platform side)
  double radius = 0.0;
  Eigen::Vector3d u_C;       ///< unit axis direction, A to B
  Eigen::Vector3d m_C;       ///< axis moment p x u
  /// The two limb planes through C, as unit normals h_j (eq. 6): each is also the
  /// line h_j . (x, y, 1) = 0 in normalised image coordinates. h_1 x h_2 is along u.
  Eigen::Vector3d h1_C, h2_C;  ///< NaN when the camera centre is on the rod's extension (seen end-on)
  double visible_fraction = 0.0;  ///< of the axis length, inside the image and not hidden
};

struct Rendering {
  cv::Mat image;  ///< CV_8UC1, camera.height x camera.width
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector2d> corner_pixels;  ///< true pixel of each BoardSpec::corners()
  std::vector<RodTruth> rods;                  ///< in MechanismModel::legs() order
};

/// Renders the scene. The end-effector pose is DKM(xi, q); WorkspaceError if q is outside.
Rendering render(const Scene& scene, const RenderOptions& options = {});

/// Renders the board alone at X_CT over the background (no mechanism, no rods), as a
/// camera calibration view: the same drawing, lens, blur and noise as render().
Rendering render_board(const CameraModel& camera, const BoardSpec& board,
                       const Eigen::Isometry3d& X_CT, const RenderOptions& options = {});

}  // namespace pmcal
