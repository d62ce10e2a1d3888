#include "pmcal/core/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <unordered_map>

#include <fmt/ranges.h>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"

namespace pmcal {

namespace {

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

/// Splits a line (already trimmed) at its commas, after checking it against the limits.
std::vector<std::string> split(std::string_view line, const std::string& source, int line_number) {
  const std::size_t fields = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
  PMCAL_THROW_UNLESS(fields <= CsvLimits::kMaxColumns, InputError,
                     "{}:{}: {} fields; at most {} are accepted", source, line_number, fields,
                     CsvLimits::kMaxColumns);
  std::vector<std::string> cells;
  cells.reserve(fields);
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    const std::string_view cell =
        trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
    PMCAL_THROW_UNLESS(cell.size() <= CsvLimits::kMaxCellBytes, InputError,
                       "{}:{}: field {} is {} bytes long; at most {} are accepted", source,
                       line_number, cells.size() + 1, cell.size(), CsvLimits::kMaxCellBytes);
    PMCAL_THROW_UNLESS(cell.empty() || cell.front() != '"', InputError,
                       "{}:{}: field {} is quoted ({}); pmcal's CSV has no quoting", source,
                       line_number, cells.size() + 1, cell.substr(0, 40));
    cells.emplace_back(cell);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

/// A header: names non-empty and distinct (a hash set: linear in the number of columns).
void check_header(const std::vector<std::string>& cells, const std::string& source,
                  int line_number) {
  std::unordered_map<std::string_view, std::size_t> seen;
  seen.reserve(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    PMCAL_THROW_UNLESS(!cells[i].empty(), InputError, "{}:{}: header column {} is empty", source,
                       line_number, i + 1);
    const auto [it, fresh] = seen.emplace(cells[i], i);
    PMCAL_THROW_UNLESS(fresh, InputError,
                       "{}:{}: header names column '{}' twice (columns {} and {})", source,
                       line_number, cells[i], it->second + 1, i + 1);
  }
}

}  // namespace

CsvTable CsvTable::parse(std::string_view text, std::string source) {
  CsvTable table;
  table.source_ = std::move(source);
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte-order mark
  const std::size_t lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) +
                            (!text.empty() && text.back() != '\n');
  PMCAL_THROW_UNLESS(lines <= CsvLimits::kMaxLines, InputError,
                     "{}: {} lines; at most {} are accepted", table.source_, lines,
                     CsvLimits::kMaxLines);
  int line_number = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto end = text.find('\n', pos);
    const std::string_view raw = text.substr(pos, end == std::string_view::npos ? end : end - pos);
    pos = end == std::string_view::npos ? text.size() + 1 : end + 1;
    ++line_number;
    const std::string_view line = trim(raw);
    PMCAL_THROW_UNLESS(line.find('\r') == std::string_view::npos, InputError,
                       "{}:{}: a carriage return inside the line (line ends must be LF or CRLF)",
                       table.source_, line_number);
    PMCAL_THROW_UNLESS(line.find('\0') == std::string_view::npos, InputError,
                       "{}:{}: a NUL byte: this is not a text file", table.source_, line_number);
    if (line.empty() || line.front() == '#') continue;
    std::vector<std::string> cells = split(line, table.source_, line_number);
    if (table.header_.empty()) {
      check_header(cells, table.source_, line_number);
      table.header_ = std::move(cells);
      continue;
    }
    PMCAL_THROW_UNLESS(cells.size() == table.header_.size(), InputError,
                       "{}: row {} (line {}) has {} fields, the header has {}", table.source_,
                       table.cells_.size() + 1, line_number, cells.size(), table.header_.size());
    table.cells_.push_back(std::move(cells));
    table.lines_.push_back(line_number);
  }
  PMCAL_THROW_UNLESS(!table.header_.empty(), InputError, "{}: empty CSV file (no header line)",
                     table.source_);
  return table;
}

CsvTable CsvTable::read(const std::filesystem::path& file) {
  std::error_code ec;
  PMCAL_THROW_UNLESS(std::filesystem::is_regular_file(file, ec), InputError,
                     "'{}' does not exist or is not a file", file.string());
  const std::uintmax_t bytes = std::filesystem::file_size(file, ec);
  PMCAL_THROW_UNLESS(!ec && bytes <= CsvLimits::kMaxFileBytes, InputError,
                     "{}: {} bytes; a CSV file may hold at most {} MiB", file.string(),
                     ec ? 0 : bytes, CsvLimits::kMaxFileBytes >> 20);
  return parse(read_text_file(file), file.string());
}

std::size_t CsvTable::column(std::string_view name) const {
  if (const auto i = find_column(name)) return *i;
  constexpr std::size_t kShown = 20;
  const std::vector<std::string> shown(header_.begin(),
                                       header_.begin() + static_cast<std::ptrdiff_t>(
                                                           std::min(header_.size(), kShown)));
  throw InputError(fmt::format("{}: missing column '{}' (the header has: {}{})", source_, name,
                               fmt::join(shown, ", "),
                               header_.size() > kShown
                                   ? fmt::format(", ... {} columns in all", header_.size())
                                   : std::string()));
}

std::optional<std::size_t> CsvTable::find_column(std::string_view name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return i;
  return std::nullopt;
}

std::vector<std::size_t> CsvTable::columns(const std::vector<std::string>& names) const {
  std::vector<std::size_t> out;
  for (const auto& name : names) out.push_back(column(name));
  return out;
}

std::string CsvTable::where(std::size_t row) const {
  return fmt::format("{}: row {} (line {})", source_, row + 1, lines_[row]);
}

double CsvTable::number(std::size_t row, std::size_t column) const {
  const std::string& cell = cells_[row][column];
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
  const bool whole = ptr == cell.data() + cell.size() && !cell.empty();
  PMCAL_THROW_UNLESS(ec != std::errc::result_out_of_range || !whole, InputError,
                     "{}: column '{}' is out of the range of a double: '{}'", where(row),
                     header_[column], cell);
  PMCAL_THROW_UNLESS(ec == std::errc() && whole, InputError,
                     "{}: column '{}' is not a number: '{}'", where(row), header_[column], cell);
  PMCAL_THROW_UNLESS(std::isfinite(value), InputError,
                     "{}: column '{}' is not a finite number: '{}'", where(row), header_[column],
                     cell);
  return value;
}

std::optional<double> CsvTable::optional_number(std::size_t row, std::size_t column) const {
  if (cells_[row][column].empty()) return std::nullopt;
  return number(row, column);
}

Eigen::VectorXd CsvTable::numbers(std::size_t row, const std::vector<std::size_t>& columns) const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(columns.size()));
  for (std::size_t i = 0; i < columns.size(); ++i) v[static_cast<Eigen::Index>(i)] = number(row, columns[i]);
  return v;
}

std::string csv_line(const std::vector<std::string>& cells) {
  return fmt::format("{}\n", fmt::join(cells, ","));
}

std::string csv_line(const Eigen::VectorXd& values) {
  std::vector<std::string> cells;
  for (Eigen::Index i = 0; i < values.size(); ++i) cells.push_back(format_double(values[i]));
  return csv_line(cells);
}

}  // namespace pmcal
