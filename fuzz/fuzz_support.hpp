// Shared by the fuzz targets: a parser's refusal (pmcal::Error) is the expected outcome
// of a bad input, so a target swallows it; any other exception, a crash, a sanitizer
// report or a leak is a defect, which libFuzzer reports with the input that caused it.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "pmcal/core/error.hpp"

namespace pmcal::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// A folder of this process's own under the temporary folder, made on first use, for the
/// parsers that take a path.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() /
                              ("pmcal-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return d;
  }();
  return dir;
}

/// Writes `content` to `name` in scratch_dir() and returns its path.
inline std::filesystem::path write_scratch(const std::string& name, std::string_view content) {
  const std::filesystem::path file = scratch_dir() / name;
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(content.data(),
                                                                static_cast<std::streamsize>(content.size()));
  return file;
}

/// Splits `text` at lines "%%" (the seed corpora's way of packing several files into one
/// input); at most `max_parts` parts, the last taking the rest.
inline std::vector<std::string_view> split_parts(std::string_view text, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const std::size_t at = text.find("\n%%\n");
    if (at == std::string_view::npos) break;
    parts.push_back(text.substr(0, at + 1));
    text.remove_prefix(at + 4);
  }
  parts.push_back(text);
  return parts;
}

/// Runs `parse`, accepting a pmcal::Error as the refusal it is.
template <typename Parse>
void expect_refusal_or_result(Parse&& parse) {
  try {
    parse();
  } catch (const pmcal::Error&) {
  }
}

}  // namespace pmcal::fuzz
