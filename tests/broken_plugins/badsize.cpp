// Broken: wrong info_size, as from a pmcal whose PluginInfo grew.
#include "pmcal/core/plugin.hpp"

using namespace pmcal;

static pmcal::PluginObject* create() { return nullptr; }

PMCAL_PLUGIN_EXPORT const PluginInfo* pmcal_plugin_entry() {
  static const PluginInfo info{sizeof(PluginInfo) + 8, alignof(PluginInfo),
                               kPluginAbiVersion, kPluginApiVersion,
                               PluginKind::kMechanism, "badsize", "0.0.1", "broken",
                               create};
  return &info;
}
