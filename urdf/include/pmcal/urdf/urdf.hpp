// URDF export and import of a mechanism's geometry, after the convention of
// docs/urdf.md. The mechanism says how its parameters map onto the URDF
// (MechanismModel::urdf_geometry, urdf_geometry.hpp); this file writes and reads the
// XML, with urdfdom, for every mechanism alike.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/parameters.hpp"

namespace pmcal {

/// Version of the convention of docs/urdf.md, recorded in every exported URDF.
inline constexpr int kUrdfConvention = 1;

struct UrdfExportOptions {
  /// Pose the URDF is drawn at (all passive joints zero there); empty: the centre of
  /// the workspace box.
  Eigen::VectorXd reference_pose;
  std::string robot_name;         ///< empty: the mechanism's name
  std::string mechanism_version;  ///< the plugin's version, recorded; empty: not recorded
};

/// The URDF of `geometry`, drawn at the reference pose. Before returning it, reads it
/// back and checks that it gives `geometry` again. Throws Error if the mechanism does
/// not describe its URDF, WorkspaceError if the reference pose is unreachable.
std::string urdf_string(const MechanismModel& model, const ParameterSet& geometry,
                        const UrdfExportOptions& options = {});

/// Writes urdf_string() to `file` atomically: an error leaves no file.
void export_urdf(const MechanismModel& model, const ParameterSet& geometry,
                 const std::filesystem::path& file, const UrdfExportOptions& options = {});

/// What a URDF's <pmcal> element records.
struct UrdfHeader {
  std::string mechanism;
  std::string mechanism_version;  ///< empty if not recorded
  int convention = 0;
  std::vector<std::string> pose_names;
  Eigen::VectorXd reference_pose;
  /// Actuator joints whose stroke has no limit on a side ("lower", "upper" or "both"),
  /// from <unlimited_stroke>: their <limit> there is only a viewer's slider range.
  std::map<std::string, std::string> unlimited_strokes;
};

/// Reads the <pmcal> element of a URDF (to learn which mechanism to load). Throws
/// InputError naming the file if it is not XML or has no valid <pmcal> element.
UrdfHeader read_urdf_header(const std::filesystem::path& file);

struct UrdfImportOptions {
  /// Largest disagreement accepted between two places of the file that carry the same
  /// quantity, and largest gap between the two frames of a closure (m, rad).
  double tolerance = 1e-6;
};

/// The geometry a URDF written after docs/urdf.md stands for, with the mechanism's
/// default fixed/free flags and the strokes of the actuator joints' <limit>: one call, for `pmcal urdf import` and for a command that
/// takes its nominal geometry from a URDF. Throws InputError naming the file and the
/// element if the file is not XML, is not a URDF urdfdom reads, is for another
/// mechanism, lacks a joint or link the convention needs, carries values that
/// disagree, has closure frames that do not meet at the reference pose, or has an
/// actuator limit with lower >= upper or that the reference pose leaves.
ParameterSet import_urdf(const MechanismModel& model, const std::filesystem::path& file,
                         const UrdfImportOptions& options = {});

/// import_urdf() on a URDF held in memory; `source` names it in messages.
ParameterSet parse_urdf(const MechanismModel& model, std::string_view text, std::string_view source,
                        const UrdfImportOptions& options = {});

}  // namespace pmcal
