#include "pmcal/observer.hpp"

#include "pmcal/error.hpp"

namespace pmcal {

Observer::~Observer() = default;

std::shared_ptr<const Observer> load_observer(const PluginLoader& loader, const std::string& name) {
  auto observer =
      std::dynamic_pointer_cast<const Observer>(loader.load(PluginKind::kObserver, name));
  PMCAL_THROW_UNLESS(observer != nullptr, PluginError,
                     "observer plugin '{}' built an object that is not an Observer", name);
  return observer;
}

}  // namespace pmcal
