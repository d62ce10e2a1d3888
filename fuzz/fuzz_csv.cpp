// CsvTable::parse (core/csv.hpp) on arbitrary bytes, then every accessor on every cell.
#include "fuzz_support.hpp"
#include "pmcal/core/csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pmcal::fuzz::expect_refusal_or_result([&] {
    const pmcal::CsvTable t = pmcal::CsvTable::parse(pmcal::fuzz::as_text(data, size), "fuzz.csv");
    for (std::size_t r = 0; r < t.rows(); ++r) {
      (void)t.where(r);
      for (std::size_t c = 0; c < t.header().size(); ++c) {
        (void)t.text(r, c);
        pmcal::fuzz::expect_refusal_or_result([&] { (void)t.optional_number(r, c); });
      }
    }
    if (!t.header().empty()) (void)t.column(t.header().back());
    (void)t.find_column("q1");
  });
  return 0;
}
