#include "pmcal/core/csv.hpp"

#include <charconv>
#include <cmath>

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

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    cells.emplace_back(trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace

CsvTable CsvTable::parse(std::string_view text, std::string source) {
  CsvTable table;
  table.source_ = std::move(source);
  int line_number = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto end = text.find('\n', pos);
    const std::string_view raw = text.substr(pos, end == std::string_view::npos ? end : end - pos);
    pos = end == std::string_view::npos ? text.size() + 1 : end + 1;
    ++line_number;
    const std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    std::vector<std::string> cells = split(line);
    if (table.header_.empty()) {
      for (std::size_t i = 0; i < cells.size(); ++i) {
        PMCAL_THROW_UNLESS(!cells[i].empty(), InputError, "{}:{}: header column {} is empty",
                           table.source_, line_number, i + 1);
        for (std::size_t j = 0; j < i; ++j)
          PMCAL_THROW_UNLESS(cells[j] != cells[i], InputError,
                             "{}:{}: header names column '{}' twice", table.source_,
                             line_number, cells[i]);
      }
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
  return parse(read_text_file(file), file.string());
}

std::size_t CsvTable::column(std::string_view name) const {
  if (const auto i = find_column(name)) return *i;
  throw InputError(fmt::format("{}: missing column '{}' (the header has: {})", source_, name,
                               fmt::join(header_, ", ")));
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
  const bool parsed = ec == std::errc() && ptr == cell.data() + cell.size() && !cell.empty();
  PMCAL_THROW_UNLESS(parsed, InputError, "{}: column '{}' is not a number: '{}'", where(row),
                     header_[column], cell);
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
