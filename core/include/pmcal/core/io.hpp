// Small file helpers shared by every writer and reader.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace pmcal {

/// Whole content of a text file; InputError naming the file if it cannot be read.
std::string read_text_file(const std::filesystem::path& file);

/// Writes `content` to a temporary file beside `file`, then renames it over `file`,
/// so that a reader never sees a half-written file. Throws InputError on failure.
void write_file_atomically(const std::filesystem::path& file, std::string_view content);

/// Shortest decimal text that reads back as exactly `value`.
std::string format_double(double value);

}  // namespace pmcal
