// Range checks shared by the subcommands' options. CLI11 names the option in its
// message ("--trials: Value -5 not in range [1 - 1000000]") and exits with 105.
// CLI11's PositiveNumber and Range let "nan" and "inf" through: kFinite does not.
#pragma once

#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

namespace pmcal::cli {

/// A finite number.
inline const CLI::Validator kFinite(
    [](std::string& text) {
      double value = 0.0;
      if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value))
        return "'" + text + "' is not a finite number";
      return std::string();
    },
    "FINITE");

inline constexpr int kMaxThreads = 1024;
inline constexpr int kMaxTrials = 1'000'000;
inline constexpr long long kMaxSeed = (1LL << 53);  // exactly representable in JSON

/// 0 (every core) to kMaxThreads.
inline const CLI::Range kThreads(0, kMaxThreads);
/// 0 to kMaxSeed.
inline const CLI::Range kSeed(0LL, kMaxSeed);

}  // namespace pmcal::cli
