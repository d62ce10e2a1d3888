// read_scene (vision/scene_file.hpp): a scene file, with the build tree's mechanism
// packages (found next to this executable, as pmcal finds them).
#include "fuzz_support.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/vision/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pmcal::PluginLoader loader;
  const auto file = pmcal::fuzz::write_scratch("scene.yaml", pmcal::fuzz::as_text(data, size));
  pmcal::fuzz::expect_refusal_or_result([&] { (void)pmcal::read_scene(file, loader); });
  return 0;
}
