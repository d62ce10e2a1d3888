// Scene files: a mechanism, its geometry, a camera and where it is, the board on
// the end-effector, render options and a list of configurations (docs/rendering.md).
// `pmcal render` reads one; experiment configurations embed the same fields.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/vision/renderer.hpp"

namespace pmcal {

struct SceneFile {
  std::string mechanism;
  std::optional<std::filesystem::path> geometry_file;  ///< else the nominal geometry
  std::vector<std::pair<std::string, double>>
      parameters;      ///< inline overrides, applied after the file
  CameraModel camera;  ///< `paper` or an intrinsics file
  std::optional<std::filesystem::path> camera_file;
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();  ///< camera pose in the base frame
  BoardSpec board;
  Eigen::Isometry3d X_ET =
      Eigen::Isometry3d::Identity();  ///< board frame T in the end-effector frame
  RenderOptions render;
  std::vector<Eigen::VectorXd> joints;  ///< `joints`: configurations to render (may be empty)
};

/// Parses the scene fields of a YAML map over the mechanism's built-in scene, if its
/// package ships one (fields not given keep it). Fields not in the scene format and not
/// in `extra_fields` (handled by the caller) are errors; every error is an InputError
/// naming `file`, the line and the field. `loader` finds the mechanism's package.
SceneFile parse_scene(const YAML::Node& doc, const std::filesystem::path& file,
                      const std::set<std::string>& extra_fields = {},
                      const PluginLoader& loader = PluginLoader());
SceneFile read_scene(const std::filesystem::path& file, const PluginLoader& loader = PluginLoader());

/// The built-in scene of a mechanism: the scene.yaml of its package (share/pmcal/
/// mechanisms/<name>/, found by `loader`), a complete scene file. InputError naming the
/// file looked for when the mechanism ships none.
SceneFile default_scene(const std::string& mechanism, const PluginLoader& loader = PluginLoader());

/// The robot's bodies of a bodies file (a package's bodies.yaml, docs/rendering.md),
/// drawn by the realism presets. InputError naming the file and the entry.
std::vector<Body> read_bodies(const std::filesystem::path& file);

/// X_BC of a camera at `position` looking at `target`, image up (-y_C) along the part
/// of `up` orthogonal to the view. InputError (prefixed by `where`) if degenerate.
Eigen::Isometry3d look_at_pose(const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                               const Eigen::Vector3d& up, const std::string& where = "");
/// `board_pose: centred`: X_ET with the board centre at E and the board parallel to the
/// image plane, printed face toward the camera, when R_BE = I (the reference pose of the
/// built-in mechanisms).
Eigen::Isometry3d centred_board_pose(const BoardSpec& board, const Eigen::Isometry3d& X_BC);

}  // namespace pmcal
