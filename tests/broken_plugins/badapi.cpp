// Broken: needs a newer plugin API than the host's.
#include "pmcal/core/plugin.hpp"

using namespace pmcal;

static pmcal::PluginObject* create() { return nullptr; }

PMCAL_PLUGIN_EXPORT const PluginInfo* pmcal_plugin_entry() {
  static const PluginInfo info{sizeof(PluginInfo), alignof(PluginInfo),
                               kPluginAbiVersion, kPluginApiVersion + 1,
                               PluginKind::kMechanism, "badapi", "0.0.1", "broken",
                               create};
  return &info;
}
