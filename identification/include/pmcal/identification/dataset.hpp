// A dataset directory (docs/dataset.md): dataset.yaml naming the mechanism and
// the nominal geometry, joints.csv, and the optional board_poses.csv and
// leg_lines.csv of `pmcal observe` (all in the camera frame C).
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pmcal/core/mechanism.hpp"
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
  std::vector<int> joint_lines;  ///< line of joints.csv that holds each sample (empty if not read)
  /// "leg_lines.csv: row R (line N)" of each (image, rod) read, for messages.
  std::map<std::pair<std::string, int>, std::string> rod_rows;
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
/// `geometry_source`): InputError naming the joints file, the row, the image, the joint,
/// its value and the stroke. Encoders never leave the stroke: a value outside it means
/// that the geometry's strokes or the dataset are wrong.
void check_joint_strokes(const Dataset& data, const ParameterSet& geometry,
                         std::string_view geometry_source);

/// Checks, before any solve, that every sample's joints assemble the mechanism of
/// `geometry`: the DKM gives a finite pose whose IKM gives the joints back, and that pose
/// lies within the workspace box widened by its own extent on each side (periodic
/// coordinates excepted). A corrupt encoder value (q1 = 1e308) fails here rather than
/// in a closed-form step that would average it in. Also checks every rod index against
/// the mechanism's rods. InputError naming the file, the row, its line and the image.
void check_dataset_rows(const Dataset& data, const MechanismModel& model,
                        const ParameterSet& geometry);

/// "joints.csv: row R (line N), image 'I'" for sample `k`.
std::string joint_row(const Dataset& data, std::size_t k);

/// Writes dataset.yaml, geometry.yaml (from `nominal`), joints.csv, board_poses.csv
/// and leg_lines.csv (header only when there is nothing to write), each atomically
/// and with round-trip digits, and copies camera_file to camera.yaml if there is one; image_dir is recorded
/// (relative to `dir` when inside it), not copied.
/// `data.dir` and `data.geometry_file` are not used. Reading the directory back gives
/// the same samples, the board rotation to rounding (it is stored as a rotation vector).
void write_dataset(const Dataset& data, const std::filesystem::path& dir,
                   const ParameterSet& nominal);

/// The files write_dataset writes into `dir`, as (name, content), dataset.yaml last,
/// without writing them (for a command that stages its output, OutputTransaction).
std::vector<std::pair<std::string, std::string>> dataset_files(const Dataset& data,
                                                               const std::filesystem::path& dir,
                                                               const ParameterSet& nominal);

}  // namespace pmcal
