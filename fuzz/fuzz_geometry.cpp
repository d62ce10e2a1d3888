// ParameterSet::update_from_yaml (core/parameters.hpp), the geometry file of every command,
// on an I4's nominal geometry; an accepted file must write back and read back.
#include "fuzz_support.hpp"
#include "i4_kernel.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pmcal::i4::I4Model model;
  pmcal::ParameterSet geometry = model.nominal();
  pmcal::fuzz::expect_refusal_or_result([&] {
    geometry.update_from_yaml(pmcal::fuzz::as_text(data, size), "fuzz-geometry.yaml");
    const std::string written = geometry.to_yaml();
    pmcal::ParameterSet again = model.nominal();
    again.update_from_yaml(written, "written-geometry.yaml");  // must not throw
  });
  return 0;
}
