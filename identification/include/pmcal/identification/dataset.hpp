// A dataset directory (docs/dataset.md): dataset.yaml naming the mechanism and
// the nominal geometry, joints.csv, and the optional board_poses.csv and
// leg_lines.csv of `pmcal observe` (all in the camera frame C).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pmcal/core/observations.hpp"
#include "pmcal/core/parameters.hpp"

namespace pmcal {

struct Dataset {
  std::filesystem::path dir;
  std::string mechanism;
  std::filesystem::path geometry_file;               ///< nominal geometry (ParameterSet YAML)
  std::filesystem::path joints_file;                 ///< where the joint values were read
  std::optional<std::filesystem::path> camera_file;  ///< OpenCV intrinsics, carried along unread
  std::optional<std::filesystem::path> image_dir;    ///< where joints.csv's image files are
  std::optional<std::string> board;                  ///< board spec (vision/board.hpp), unread here
  std::vector<Sample> samples;                       ///< in joints.csv order
};

/// The `mechanism` field of DIR/dataset.yaml, so that the caller can load its plugin
/// (and learn num_actuators) before read_dataset. Checks the whole dataset.yaml.
std::string read_dataset_mechanism(const std::filesystem::path& dir);

/// Reads and checks the whole dataset: every error (missing or unknown file or field,
/// wrong q columns, unknown or duplicate image, duplicate (image, rod), non-finite or
/// non-positive standard deviation, zero direction) is an InputError naming the file
/// and row, raised here. Directions u are normalised. Rod indices are checked to be
/// >= 0 only: the caller checks them against MechanismModel::legs().size().
Dataset read_dataset(const std::filesystem::path& dir, int num_actuators);

/// Checks every sample's joint values against the strokes of `geometry` (read from
/// `geometry_source`): InputError naming the joints file, the image, the joint, its
/// value and the stroke. Encoders never leave the stroke: a value outside it means
/// that the geometry's strokes or the dataset are wrong.
void check_joint_strokes(const Dataset& data, const ParameterSet& geometry,
                         std::string_view geometry_source);

/// Writes dataset.yaml, geometry.yaml (from `nominal`), joints.csv, board_poses.csv
/// and leg_lines.csv (header only when there is nothing to write), each atomically
/// and with round-trip digits, and copies camera_file to camera.yaml if there is one; image_dir is recorded
/// (relative to `dir` when inside it), not copied.
/// `data.dir` and `data.geometry_file` are not used. Reading the directory back gives
/// the same samples, the board rotation to rounding (it is stored as a rotation vector).
void write_dataset(const Dataset& data, const std::filesystem::path& dir,
                   const ParameterSet& nominal);

}  // namespace pmcal
