// Broken: exports a misspelt entry point, so the loader finds no pmcal_plugin_entry.
#include "pmcal/core/plugin.hpp"

PMCAL_PLUGIN_EXPORT const pmcal::PluginInfo* pmcal_plugin_entry_v0() { return nullptr; }
