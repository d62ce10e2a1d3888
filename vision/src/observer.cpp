#include "pmcal/vision/observer.hpp"

#include "pmcal/core/error.hpp"

namespace pmcal {

Observer::~Observer() = default;

void check_observer_image(const ObserverContext& c, const cv::Mat& grey, const Sample& sample) {
  PMCAL_THROW_UNLESS(
      grey.type() == CV_8UC1 && grey.cols == c.camera.width && grey.rows == c.camera.height,
      InputError, "image '{}': expected an 8-bit grey image of {} x {} pixels, got {} x {} (type {})",
      sample.image, c.camera.width, c.camera.height, grey.cols, grey.rows, grey.type());
}

std::shared_ptr<const Observer> load_observer(const PluginLoader& loader, const std::string& name) {
  auto observer =
      std::dynamic_pointer_cast<const Observer>(loader.load(PluginKind::kObserver, name));
  PMCAL_THROW_UNLESS(observer != nullptr, PluginError,
                     "observer plugin '{}' built an object that is not an Observer", name);
  return observer;
}

}  // namespace pmcal
