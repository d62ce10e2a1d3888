// Broken: the entry point returns no info.
#include "pmcal/core/plugin.hpp"

PMCAL_PLUGIN_EXPORT const pmcal::PluginInfo* pmcal_plugin_entry() { return nullptr; }
