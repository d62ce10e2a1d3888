// Broken: its info has no factory.
#include "pmcal/core/plugin.hpp"

using namespace pmcal;

PMCAL_PLUGIN_EXPORT const PluginInfo* pmcal_plugin_entry() {
  static const PluginInfo info{sizeof(PluginInfo), alignof(PluginInfo),
                               kPluginAbiVersion, kPluginApiVersion,
                               PluginKind::kMechanism, "nofactory", "0.0.1", "broken",
                               nullptr};
  return &info;
}
