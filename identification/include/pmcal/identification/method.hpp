// A calibration method: recorded samples in, a geometry out. Every method is one
// object behind this interface, whatever it does inside:
// - an error-term mixture ("ikm", "legs", "jacobian", "joint", "a+b"): one
//   least-squares problem over the terms' residual blocks (calibrate.hpp), with
//   the covariance of its result;
// - a method plugin (kind kMethod, file pmcal_method_<name>.so), such as the I4's
//   four-step legs procedure (shipped in the I4's folder), which may give no
//   covariance.
// A method says which mechanisms it supports and which pose sets it needs beyond
// the common ones, so that the command line, the campaign and the simulator treat
// every method alike.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"
#include "pmcal/core/parameters.hpp"
#include "pmcal/core/plugin.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/loader/loader.hpp"

namespace pmcal {

/// Kinds of pose set a method can ask for (Method::pose_sets()).
namespace pose_set_kinds {
/// Each actuator i held at two values while the others move: sets locked_1 ..
/// locked_n, `pose_sets.locked` poses per value (locked_actuator_set, simulate.hpp).
inline constexpr const char* kLockedActuators = "locked_actuators";
}  // namespace pose_set_kinds

struct MethodOptions {
  IdentifyOptions identify;
  /// Check the pose set before any long work (calibrate()'s checks); the campaign's
  /// Monte Carlo trials, whose sets were checked at the truth, skip them.
  bool checked = true;
};

struct MethodResult {
  std::string method;
  ParameterSet geometry;  ///< the nominal with the identified parameters replaced
  /// Parameters the method estimated (names), in geometry order.
  std::vector<std::string> estimated;
  int poses = 0;  ///< identification poses used
  /// Least-squares methods: the identification (covariance, identifiability,
  /// residuals). Empty for a method without covariance.
  std::optional<Identification> identification;
  /// The camera pose and board offset at the solution, if the method estimates them.
  std::optional<Setup> setup;
  /// Per-method figures (name, value in SI units) and a line of text, for reports.
  std::vector<std::pair<std::string, double>> diagnostics;
  std::string summary;

  bool has_covariance() const { return identification.has_value(); }
};

class Method : public PluginObject {
 public:
  ~Method() override;
  virtual std::string name() const = 0;
  /// The mechanisms it applies to, by name; empty: every mechanism.
  virtual std::vector<std::string> mechanisms() const { return {}; }
  /// Whether its result carries a covariance (a least-squares fit of all the data).
  virtual bool gives_covariance() const = 0;
  /// Pose-set kinds (pose_set_kinds) it needs beyond the common sets.
  virtual std::vector<std::string> pose_sets() const { return {}; }
  /// Calibrates `nominal`'s free parameters from `samples`. Throws InputError when
  /// the samples lack what it needs, naming the set or image.
  virtual MethodResult run(const MechanismModel& model, const ParameterSet& nominal,
                           const std::vector<Sample>& samples,
                           const MethodOptions& options = {}) const = 0;

  bool supports(const MechanismModel& model) const;
  /// Throws InputError naming the method and the mechanism if it does not support it.
  void check_supports(const MechanismModel& model) const;
};

/// The method `name`: a method plugin of that name if there is one on the loader's
/// path, otherwise an error-term mixture (load_terms). Throws PluginError if neither.
std::shared_ptr<const Method> load_method(const PluginLoader& loader, const std::string& name);

/// Every method plugin on the loader's path that supports `model` (not the mixtures).
std::vector<std::shared_ptr<const Method>> method_plugins_for(const PluginLoader& loader,
                                                              const MechanismModel& model);

}  // namespace pmcal

/// Exports a method plugin whose object is `new MethodType()`.
#define PMCAL_METHOD_PLUGIN(MethodType, NAME, VERSION, DESCRIPTION)                            \
  PMCAL_PLUGIN_EXPORT const ::pmcal::PluginInfo* pmcal_plugin_entry() {                        \
    static const ::pmcal::PluginInfo info{                                                    \
        sizeof(::pmcal::PluginInfo), alignof(::pmcal::PluginInfo), ::pmcal::kPluginAbiVersion, \
        ::pmcal::kPluginApiVersion,  ::pmcal::PluginKind::kMethod, NAME, VERSION,              \
        DESCRIPTION,                                                                          \
        []() -> ::pmcal::PluginObject* { return static_cast<::pmcal::Method*>(new MethodType()); }}; \
    return &info;                                                                             \
  }
