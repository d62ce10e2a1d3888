// A simulated calibration session, as `pmcal simulate` writes it: a true robot
// (geometry, camera and board placement), the nominal geometry the calibration
// starts from, the pose sets of every method, and their observations, either
// rendered images or direct noisy measurements (pmcal/identification/simulate.hpp).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "pmcal/loader/loader.hpp"
#include "pmcal/core/observations.hpp"
#include "pmcal/core/parameters.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal/identification/method.hpp"
#include "pmcal/identification/simulate.hpp"

namespace pmcal {

/// Poses per set. `locked`: poses per locked value of each actuator (two locked
/// values, +-0.15 m about the centre), for methods that ask for the locked-actuator
/// sets (such as the I4's four-step legs method).
struct PoseCounts {
  int base_rotation = 20;
  int base_translation = 20;
  int identification = 20;
  int validation = 20;
  int line = 11;
  int locked = 5;
};

/// Everything that defines a simulated session.
struct SessionSpec {
  std::shared_ptr<const MechanismModel> model;
  ParameterSet nominal;  ///< what the calibration starts from (the scene's geometry)
  ParameterSet truth;    ///< the simulated robot
  Setup setup;           ///< true X_CB, X_ET
  CameraModel camera;
  BoardSpec board;
  RenderOptions render;
  PoseCounts counts;
  double line_length = 0.5;  ///< m, along pose coordinate line_axis (Table III: 500 mm along x_B)
  int line_axis = 0;         ///< index into the pose coordinates
  bool images = true;        ///< measurement: rendered images (else direct observations)
  NoiseLevels noise;         ///< direct path
  std::uint64_t seed = 1;    ///< pose sets, truth draw and noise
  /// Pose-set kinds the session's methods asked for (pose_set_kinds, method.hpp).
  std::set<std::string> pose_set_kinds;
};

/// A map of NoiseLevels fields (board_position, board_angle, leg_direction, leg_moment).
NoiseLevels parse_noise(const YAML::Node& node, const std::filesystem::path& file,
                        const std::string& field);

/// The fields a session adds to a scene file (parse_scene's extra fields).
const std::set<std::string>& session_fields();

/// A session on the scene `scene` with the session fields of `doc` (truth,
/// pose_sets, measurement, noise, seed); `doc`'s other fields are not looked at.
SessionSpec session_from_scene(const PluginLoader& loader, const SceneFile& scene,
                               const YAML::Node& doc, const std::filesystem::path& file);

/// Reads a session from a YAML map: the scene fields (parse_scene; `geometry` is the
/// nominal) and truth, pose_sets, measurement, noise, seed. Fields of `extra` are
/// left to the caller. InputError naming `file`, line and field.
SessionSpec parse_session(const PluginLoader& loader, const YAML::Node& doc,
                          const std::filesystem::path& file,
                          const std::set<std::string>& extra = {});

/// Adds the pose sets that `method` asks for to `spec`. Throws InputError, prefixed by
/// `where`, if the session's counts cannot give them (locked sets: `pose_sets.locked` >= 2).
void add_method_pose_sets(SessionSpec& spec, const Method& method, const std::string& where);

/// The pose sets' samples (encoder values, set label, image name `NNNN.png`),
/// without observations, drawn from spec.seed. WorkspaceError if a set cannot be
/// reached.
std::vector<Sample> session_joints(const SessionSpec& spec);

/// What an ideal camera sees of `joints` (observe() with spec.truth, spec.setup).
std::vector<Sample> true_observations(const SessionSpec& spec, const std::vector<Sample>& joints,
                                      const NoiseLevels& sigma);

/// The true observations plus Gaussian noise `noise` (sigma fields set from it),
/// the noise drawn from `seed`, sample by sample in order.
std::vector<Sample> direct_observations(const SessionSpec& spec, const std::vector<Sample>& joints,
                                        const NoiseLevels& noise, std::uint64_t seed);

/// InputError (naming `file`) when the camera sees no rod, or not the board, at the
/// workspace centre and a few workspace poses (projection of the true geometry).
void check_visibility(const SessionSpec& spec, const std::filesystem::path& file);

/// Renders every sample's image to dir/<sample.image> (PNG, written atomically),
/// `threads` at a time; each image's sensor noise seeded from spec.render.seed and its index.
void render_images(const SessionSpec& spec, const std::vector<Sample>& joints,
                   const std::filesystem::path& dir, int threads);

/// Per-axis differences of observed against true observations (matched by image
/// and rod): what the observers achieved, in NoiseLevels' terms. `levels` is robust
/// (from the median squared error, as a Gaussian's: median chi^2 is 2.366 in 3D, 1.386
/// in 2D), `rms` the plain RMS; `outliers` counts errors beyond 5 robust sd.
struct MeasuredNoise {
  NoiseLevels levels;
  NoiseLevels rms;
  int board_outliers = 0, rod_outliers = 0;
  int boards = 0, rods = 0;  ///< compared
  int boards_missing = 0, rods_missing = 0;
  Eigen::Vector3d board_position_bias = Eigen::Vector3d::Zero();  ///< mean error, m
};
MeasuredNoise measure_noise(const std::vector<Sample>& observed, const std::vector<Sample>& truth);

/// Writes the dataset (docs/dataset.md) of a session: dataset.yaml, geometry.yaml
/// (nominal), joints.csv, the observations of `samples`, camera.yaml, and truth/ (a
/// dataset of the true observations with the true geometry, and setup.yaml with X_CB
/// and X_ET). With `image_dir` set, dataset.yaml records images/ and the board.
void write_session_dataset(const SessionSpec& spec, const std::vector<Sample>& samples,
                           const std::vector<Sample>& truth, const std::filesystem::path& dir,
                           bool with_images);

}  // namespace pmcal
