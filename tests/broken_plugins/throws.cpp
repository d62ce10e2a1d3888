// Broken: the factory throws an InputError.
#include "pmcal/core/error.hpp"
#include "pmcal/core/plugin.hpp"

using namespace pmcal;

static pmcal::PluginObject* create() { throw InputError("throws: the factory refuses to build"); }

PMCAL_PLUGIN_EXPORT const PluginInfo* pmcal_plugin_entry() {
  static const PluginInfo info{sizeof(PluginInfo), alignof(PluginInfo),
                               kPluginAbiVersion, kPluginApiVersion,
                               PluginKind::kMechanism, "throws", "0.0.1", "broken",
                               create};
  return &info;
}
