// The plugin that fuzz_plugin_info has the loader open: its PluginInfo is whatever the
// fuzz input says (pmcal_fuzz_set_info), so that the loader's checks of a plugin's info
// see arbitrary sizes, versions, kinds, names and factories.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "pmcal/core/plugin.hpp"

namespace {

pmcal::PluginInfo g_info{};
bool g_no_info = false;
int g_factory = 0;  // 0: returns no object, 1: throws std::runtime_error, 2: throws an int
std::string g_strings;

pmcal::PluginObject* factory() {
  if (g_factory == 1) throw std::runtime_error("fuzz factory");
  if (g_factory == 2) throw 42;
  return nullptr;
}

}  // namespace

/// Input: a flag byte (bit 0: entry returns null; bits 1-4: name, version, description,
/// create absent; bits 5-6: the factory's behaviour), five 32-bit fields (info_size,
/// info_align, abi_version, api_version, kind), then name, version and description
/// separated by NUL bytes.
PMCAL_PLUGIN_EXPORT void pmcal_fuzz_set_info(const std::uint8_t* data, std::size_t size) {
  const std::uint8_t flags = size > 0 ? data[0] : 0;
  std::uint32_t fields[5] = {};
  const std::size_t head = 1 + sizeof(fields);
  if (size > 1) std::memcpy(fields, data + 1, std::min(size - 1, sizeof(fields)));
  g_strings.assign(size > head ? reinterpret_cast<const char*>(data + head) : "",
                   size > head ? size - head : 0);
  g_strings.append(3, '\0');
  const char* name = g_strings.c_str();
  const char* version = name + std::strlen(name) + 1;
  const char* description = version + std::strlen(version) + 1;
  g_no_info = flags & 1;
  g_factory = (flags >> 5) & 3;
  g_info = pmcal::PluginInfo{fields[0],
                             fields[1],
                             fields[2],
                             fields[3],
                             static_cast<pmcal::PluginKind>(fields[4]),
                             (flags & 2) ? nullptr : name,
                             (flags & 4) ? nullptr : version,
                             (flags & 8) ? nullptr : description,
                             (flags & 16) ? nullptr : &factory};
}

PMCAL_PLUGIN_EXPORT const pmcal::PluginInfo* pmcal_plugin_entry() {
  return g_no_info ? nullptr : &g_info;
}
