// Plain CSV with a header line: comma separated, no quoting, '#' comment lines
// and blank lines skipped, a UTF-8 byte-order mark and CRLF line ends accepted.
// Every error names the file, the line and the column. Inputs beyond the limits
// below are refused before they are parsed (docs/formats.md, "Limits and refusals").
#pragma once

#include <cstddef>
#include <cstdint>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace pmcal {

/// What CsvTable accepts; larger inputs are an InputError naming the file and line.
struct CsvLimits {
  static constexpr std::uintmax_t kMaxFileBytes = 512ull << 20;  ///< 512 MiB
  static constexpr std::size_t kMaxColumns = 1000;
  static constexpr std::size_t kMaxLines = 1'000'000;  ///< comments and blank lines included
  static constexpr std::size_t kMaxCellBytes = 4096;
};

class CsvTable {
 public:
  /// Parses `text`; `source` names it in error messages.
  static CsvTable parse(std::string_view text, std::string source);
  static CsvTable read(const std::filesystem::path& file);

  const std::string& source() const { return source_; }
  const std::vector<std::string>& header() const { return header_; }
  std::size_t rows() const { return cells_.size(); }
  /// Line of the file that holds data row `row` (0-based row, 1-based line).
  int line(std::size_t row) const { return lines_[row]; }

  /// Index of column `name`; InputError naming the file and the expected columns if absent.
  std::size_t column(std::string_view name) const;
  /// Index of column `name`, or nullopt if the table has none (for optional columns).
  std::optional<std::size_t> find_column(std::string_view name) const;
  /// Indices of `names`, in that order.
  std::vector<std::size_t> columns(const std::vector<std::string>& names) const;
  /// Cell as a finite double; InputError naming file, row, line and column otherwise.
  double number(std::size_t row, std::size_t column) const;
  /// Like number(), but an empty cell is absent (nullopt) rather than an error.
  std::optional<double> optional_number(std::size_t row, std::size_t column) const;
  /// Cell text, trimmed of surrounding blanks.
  const std::string& text(std::size_t row, std::size_t column) const { return cells_[row][column]; }
  /// The cells of `columns` in `row` as numbers.
  Eigen::VectorXd numbers(std::size_t row, const std::vector<std::size_t>& columns) const;
  /// "file: row R (line N)", for messages about a row.
  std::string where(std::size_t row) const;

 private:
  std::string source_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> cells_;
  std::vector<int> lines_;
};

/// Writes rows of numbers as CSV text with round-trip digits.
std::string csv_line(const std::vector<std::string>& cells);
std::string csv_line(const Eigen::VectorXd& values);

}  // namespace pmcal
