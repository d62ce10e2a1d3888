// An observer, as a plugin: it measures something in one image and adds it to the
// image's sample. observe_images() knows observers only by what they say they measure
// (measures(), needs_setup()), never by name.
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"
#include "pmcal/core/plugin.hpp"
#include "pmcal/core/observations.hpp"

namespace pmcal {

/// What an observer knows besides the image.
struct ObserverContext {
  const MechanismModel* model = nullptr;
  Eigen::VectorXd xi;  ///< nominal geometry, to predict where the rods are
  CameraModel camera;
  BoardSpec board;
  /// Approximate camera pose and board offset (e.g. initial_setup() on the board
  /// poses). The legs observer needs it; the board observer does not.
  std::optional<Setup> setup;
  double time_budget_s = 0.5;  ///< per image and observer
};

/// One object an observer looked for in one image (a row of observe_diagnostics.csv).
struct ObjectStatus {
  std::string object;    ///< "rod 3", "board"
  bool measured = false;
  std::string evidence;  ///< what it was measured from, e.g. "vanishing_point", "limbs"
  std::string reason;    ///< why refused, or what was not kept (e.g. the line position)
  double chi2 = std::numeric_limits<double>::quiet_NaN();  ///< per dof, of a consistency test
};

/// What an observer reports beside the measurements it adds.
struct ObserverReport {
  std::vector<std::string> missing;  ///< one line per thing not measured, and why
  std::vector<ObjectStatus> objects;  ///< per object looked for (may be empty)
};

/// What an observer measures, i.e. which fields of a Sample it fills.
struct ObserverMeasures {
  bool board_pose = false;  ///< Sample::board. Such observers run first: their board
                            ///< poses locate the camera for the others.
  bool rod_lines = false;   ///< Sample::rods
};

class Observer : public PluginObject {
 public:
  ~Observer() override;
  virtual std::string name() const = 0;
  /// True if it needs ObserverContext::setup (then it runs after the camera is located).
  virtual bool needs_setup() const = 0;
  /// observe_images() clears these fields of a sample before the observer runs on it.
  virtual ObserverMeasures measures() const = 0;
  /// Measures in `grey` (CV_8UC1) of the sample taken at `sample.q`, adding to `sample`
  /// (the fields of measures()). Draws what it found on `overlay` (CV_8UC3) when not null.
  /// Not finding something is reported, not thrown; bad input throws InputError.
  virtual ObserverReport observe(const ObserverContext& context, const cv::Mat& grey,
                                 Sample& sample, cv::Mat* overlay) const = 0;
};

/// Throws InputError, naming the sample's image, unless `grey` is an 8-bit grey image
/// of the camera's size: the check every observer makes first.
void check_observer_image(const ObserverContext& context, const cv::Mat& grey, const Sample& sample);

/// Loads the observer plugin `name` (file pmcal_observer_<name>.so).
std::shared_ptr<const Observer> load_observer(const PluginLoader& loader, const std::string& name);

}  // namespace pmcal

/// Exports an observer plugin whose object is `new ObserverType()`.
#define PMCAL_OBSERVER_PLUGIN(ObserverType, NAME, VERSION, DESCRIPTION)                      \
  PMCAL_PLUGIN_EXPORT const ::pmcal::PluginInfo* pmcal_plugin_entry() {                      \
    static const ::pmcal::PluginInfo info{                                                  \
        sizeof(::pmcal::PluginInfo), alignof(::pmcal::PluginInfo), ::pmcal::kPluginAbiVersion, \
        ::pmcal::kPluginApiVersion,  ::pmcal::PluginKind::kObserver, NAME, VERSION,            \
        DESCRIPTION,                                                                        \
        []() -> ::pmcal::PluginObject* { return static_cast<::pmcal::Observer*>(new ObserverType()); }}; \
    return &info;                                                                           \
  }
