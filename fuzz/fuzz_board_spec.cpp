// parse_board_spec (vision/board.hpp), then the geometry of an accepted board.
#include "fuzz_support.hpp"
#include "pmcal/vision/board.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pmcal::fuzz::expect_refusal_or_result([&] {
    const pmcal::BoardSpec spec = pmcal::parse_board_spec(pmcal::fuzz::as_text(data, size));
    (void)spec.corners();
    (void)spec.size();
    (void)pmcal::parse_board_spec(spec.text());  // what text() writes must read back
  });
  return 0;
}
