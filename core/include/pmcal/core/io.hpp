// Small file helpers shared by every writer and reader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace pmcal {

/// Whole content of a text file; InputError naming the file if it cannot be read.
std::string read_text_file(const std::filesystem::path& file);

/// Writes `content` to a temporary file beside `file`, then renames it over `file`,
/// so that a reader never sees a half-written file. Throws InputError on failure.
void write_file_atomically(const std::filesystem::path& file, std::string_view content);

/// What a structured input file may hold before pmcal refuses it (docs/formats.md,
/// "Limits and refusals"). The parsers behind them (yaml-cpp, cv::FileStorage,
/// tinyxml, nlohmann::json) recurse once per level and keep every node in memory.
inline constexpr std::uintmax_t kMaxStructuredFileBytes = std::uintmax_t{64} << 20;
inline constexpr int kMaxNestingDepth = 64;
inline constexpr std::size_t kMaxStructuredItems = 1'000'000;  ///< values, keys and entries

enum class TextFormat { kYaml, kXml, kJson };

/// Throws InputError naming `source` and the line if `text` nests deeper than
/// kMaxNestingDepth (brackets and indentation for YAML, brackets for JSON, elements
/// for XML) or, for YAML and JSON, holds more than kMaxStructuredItems items. One
/// linear scan; it does not validate the syntax, which the parser does afterwards.
void check_nesting_depth(std::string_view text, std::string_view source, TextFormat format);

/// read_text_file() for a file a recursive parser reads next: refuses a file larger
/// than kMaxStructuredFileBytes, one that is not a regular file, and one that
/// check_nesting_depth() refuses; `what` names the file's role ("geometry file").
std::string read_structured_file(const std::filesystem::path& file, TextFormat format,
                                 std::string_view what);

/// Shortest decimal text that reads back as exactly `value`.
std::string format_double(double value);

}  // namespace pmcal
