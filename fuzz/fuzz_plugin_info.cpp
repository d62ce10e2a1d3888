// PluginLoader::inspect (loader/loader.hpp) on a file named like a plugin: dlopen, the
// entry point and the PluginInfo checks. Inputs are mostly refused by dlopen; the seeds
// include truncated and altered ELF files.
#include "fuzz_support.hpp"
#include "pmcal/loader/loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file =
      pmcal::fuzz::write_scratch("pmcal_mechanism_fuzz.so", pmcal::fuzz::as_text(data, size));
  pmcal::fuzz::expect_refusal_or_result([&] { (void)pmcal::PluginLoader::inspect(file); });
  return 0;
}
