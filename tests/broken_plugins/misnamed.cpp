// Broken: the file is pmcal_mechanism_misnamed.so, but its info declares "other".
#include "pmcal/core/plugin.hpp"

using namespace pmcal;

static pmcal::PluginObject* create() { return nullptr; }

PMCAL_PLUGIN_EXPORT const PluginInfo* pmcal_plugin_entry() {
  static const PluginInfo info{sizeof(PluginInfo), alignof(PluginInfo),
                               kPluginAbiVersion, kPluginApiVersion,
                               PluginKind::kMechanism, "other", "0.0.1", "broken",
                               create};
  return &info;
}
