// read_experiment_config (experiment/experiment.hpp): an experiment configuration, its
// session fields and its methods (whose plugins it loads from the build tree).
#include "fuzz_support.hpp"
#include "pmcal/experiment/experiment.hpp"
#include "pmcal/loader/loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pmcal::PluginLoader loader;
  const auto file = pmcal::fuzz::write_scratch("experiment.yaml", pmcal::fuzz::as_text(data, size));
  pmcal::fuzz::expect_refusal_or_result([&] { (void)pmcal::read_experiment_config(loader, file); });
  return 0;
}
