// Geometry parameters of a mechanism: named, with a nominal value, a unit and a
// fixed/free flag, stored as one vector xi that the kinematics take; and the
// actuators' strokes, which belong to the geometry but are never identified.
#pragma once

#include <cstddef>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace pmcal {

/// What a mechanism declares about one of its geometry parameters.
struct ParameterInfo {
  std::string name;
  double nominal = 0.0;
  std::string unit;         ///< "m", "rad", ...
  std::string description;  ///< one line, for docs and YAML comments
  bool fixed = false;       ///< not identified unless the user frees it
  double lower = -std::numeric_limits<double>::infinity();  ///< physical bounds, kept by
  double upper = std::numeric_limits<double>::infinity();   ///< every identification
};

/// The stroke of each actuator: joint i may take values in [lower[i], upper[i]]
/// (joint units; -inf or +inf on a side without a limit).
struct Strokes {
  Eigen::VectorXd lower, upper;
};

/// Values of a mechanism's parameters, in the mechanism's order, and its actuators'
/// strokes.
///
/// Invariants: values().size() == info().size() == the fixed flags' count;
/// strokes() has one entry per actuator, none NaN, lower < upper.
class ParameterSet {
 public:
  ParameterSet() = default;
  /// Nominal values and flags of `info`; `strokes` are the kernel's defaults
  /// (MechanismModel::joint_limits()), empty for a set without actuators.
  ParameterSet(std::string mechanism, std::vector<ParameterInfo> info, Strokes strokes = {});

  const std::string& mechanism() const { return mechanism_; }
  std::size_t size() const { return info_.size(); }
  const std::vector<ParameterInfo>& info() const { return info_; }

  const Eigen::VectorXd& values() const { return values_; }
  Eigen::VectorXd& values() { return values_; }
  double value(std::string_view name) const { return values_[index(name)]; }
  void set(std::string_view name, double value);
  /// set() for a value read from a file: InputError naming `where` unless `name` is a
  /// parameter and `value` is finite and within its physical bounds (ParameterInfo).
  void set_checked(std::string_view name, double value, std::string_view where);

  bool fixed(std::size_t i) const { return fixed_[i]; }
  void set_fixed(std::string_view name, bool fixed) { fixed_[index(name)] = fixed; }
  /// Indices of the free parameters, in order.
  std::vector<std::size_t> free_indices() const;

  const Strokes& strokes() const { return strokes_; }
  int num_actuators() const { return static_cast<int>(strokes_.lower.size()); }
  /// Replaces the strokes; throws InputError naming `source` unless there is one per
  /// actuator, none NaN, and lower < upper.
  void set_strokes(const Strokes& strokes, std::string_view source = "strokes");

  /// Index of `name`; throws InputError listing the valid names if unknown.
  std::size_t index(std::string_view name) const;
  std::optional<std::size_t> find(std::string_view name) const;

  /// Overrides values and flags from a YAML document:
  ///   mechanism: i4
  ///   parameters: {H: 0.4, L: 1.001}   # a subset; others keep their value
  ///   fixed: [r_pinion]                # optional; replaces the default flags
  ///   free: [L]                        # optional; frees these
  ///   strokes: {q1: [0, 0.3], ...}     # optional; every actuator, ~ for no limit
  /// `source` names the document in error messages.
  void update_from_yaml(std::string_view yaml_text, std::string_view source);
  void load_yaml(const std::filesystem::path& file);

  /// The YAML above with every parameter, unit comments, and round-trip digits; the
  /// strokes unless every side is unlimited.
  std::string to_yaml() const;
  /// Writes to_yaml() atomically (temporary file, then rename).
  void save_yaml(const std::filesystem::path& file) const;

 private:
  std::string mechanism_;
  std::vector<ParameterInfo> info_;
  Eigen::VectorXd values_;
  std::vector<bool> fixed_;
  Strokes strokes_;
};

}  // namespace pmcal
