// The URDF reader (urdf/urdf.hpp): read_urdf_header on a file, parse_urdf of an I4.
#include "fuzz_support.hpp"
#include "i4_kernel.hpp"
#include "pmcal/urdf/urdf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pmcal::i4::I4Model model;
  const std::string_view text = pmcal::fuzz::as_text(data, size);
  const auto file = pmcal::fuzz::write_scratch("robot.urdf", text);
  pmcal::fuzz::expect_refusal_or_result([&] { (void)pmcal::read_urdf_header(file); });
  pmcal::fuzz::expect_refusal_or_result([&] { (void)pmcal::parse_urdf(model, text, "fuzz.urdf"); });
  return 0;
}
