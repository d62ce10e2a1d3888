// The loader's reading of a plugin's info (loader/loader.hpp): PluginLoader::inspect and
// load() on a plugin (fuzz_plugin_helper.cpp) whose PluginInfo the input fills. The bytes
// of a plugin file itself are not fuzzed: they go to the system's dynamic loader, which
// trusts its input as it trusts the code it runs (docs/reliability.md).
#include <dlfcn.h>

#include <cstdlib>

#include "fuzz_support.hpp"
#include "pmcal/loader/loader.hpp"

namespace {

using SetInfo = void (*)(const std::uint8_t*, std::size_t);

SetInfo helper() {
  // Held open for the whole run, so that the loader's dlopen gets this same copy.
  static void* handle = ::dlopen(PMCAL_FUZZ_PLUGIN, RTLD_NOW | RTLD_LOCAL);
  if (!handle) std::abort();
  static const auto set = reinterpret_cast<SetInfo>(::dlsym(handle, "pmcal_fuzz_set_info"));
  if (!set) std::abort();
  return set;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = PMCAL_FUZZ_PLUGIN;
  static const pmcal::PluginLoader loader({file.parent_path()}, false);
  helper()(data, size);
  pmcal::fuzz::expect_refusal_or_result([&] { (void)pmcal::PluginLoader::inspect(file); });
  pmcal::fuzz::expect_refusal_or_result([&] { (void)loader.load_mechanism("fuzz"); });
  pmcal::fuzz::expect_refusal_or_result([&] { (void)loader.list(); });
  return 0;
}
