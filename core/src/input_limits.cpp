// Bounds checked before a recursive parser sees a file (io.hpp).
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"

namespace pmcal {

namespace {

const char* format_name(TextFormat format) {
  switch (format) {
    case TextFormat::kYaml: return "YAML";
    case TextFormat::kXml: return "XML";
    case TextFormat::kJson: return "JSON";
  }
  return "structured";
}

[[noreturn]] void too_deep(std::string_view source, std::size_t line, TextFormat format) {
  throw InputError(fmt::format(
      "{}:{}: the {} nests deeper than {} levels; pmcal refuses deeper files (a parser "
      "recurses once per level)",
      source, line, format_name(format), kMaxNestingDepth));
}

[[noreturn]] void too_many(std::string_view source, std::size_t line, TextFormat format) {
  throw InputError(fmt::format(
      "{}:{}: the {} holds more than {} items (values, keys and list entries); pmcal refuses "
      "larger files",
      source, line, format_name(format), kMaxStructuredItems));
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

/// YAML: block levels from indentation and "- " entries (a stack of columns, as a
/// tokenizer keeps), plus flow levels from brackets outside quotes and comments.
void check_yaml(std::string_view text, std::string_view source) {
  std::vector<std::size_t> columns;  // block levels open on the current line
  int flow = 0;
  char quote = 0;                     // inside a quoted scalar that spans lines
  std::size_t items = 0, line = 0, pos = 0;
  std::size_t literal_indent = std::string_view::npos;  // inside a | or > block scalar
  while (pos < text.size()) {
    ++line;
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view l = text.substr(pos, end - pos);
    pos = end + 1;
    std::size_t i = 0;
    while (i < l.size() && l[i] == ' ') ++i;
    const bool blank = i == l.size() || is_blank(l[i]);
    if (literal_indent != std::string_view::npos) {
      if (blank || i > literal_indent) continue;
      literal_indent = std::string_view::npos;
    }
    if (quote == 0 && flow == 0) {
      if (blank || l[i] == '#') continue;
      if (l[i] == '%' || l.substr(i, 3) == "---" || l.substr(i, 3) == "...") continue;
      const std::size_t indent = i;
      while (!columns.empty() && columns.back() >= indent) columns.pop_back();
      columns.push_back(indent);
      // "- - x" and "? - x" open one level per indicator.
      while (i + 1 < l.size() && (l[i] == '-' || l[i] == '?') && l[i + 1] == ' ') {
        i += 2;
        while (i < l.size() && l[i] == ' ') ++i;
        columns.push_back(i);
        ++items;
      }
      if (columns.size() > static_cast<std::size_t>(kMaxNestingDepth)) too_deep(source, line, TextFormat::kYaml);
    }
    bool token_start = true;
    for (; i < l.size(); ++i) {
      const char c = l[i];
      if (quote) {
        if (quote == '"' && c == '\\') ++i;
        else if (c == quote) quote = 0;
        token_start = false;
        continue;
      }
      if (c == '#' && (i == 0 || is_blank(l[i - 1]))) break;
      bool opens = false;  // a bracket inside a plain scalar opens nothing
      if ((c == '"' || c == '\'') && token_start) {
        quote = c;
      } else if ((c == '[' || c == '{') && (token_start || flow > 0)) {
        opens = true;
        if (++flow + static_cast<int>(columns.size()) > kMaxNestingDepth)
          too_deep(source, line, TextFormat::kYaml);
      } else if ((c == ']' || c == '}') && flow > 0) {
        --flow;
      } else if (c == ',' && flow > 0) {
        ++items;
      } else if (c == ':' && (i + 1 == l.size() || is_blank(l[i + 1]))) {
        ++items;
      }
      token_start = is_blank(c) || opens || (c == ',' && flow > 0);
    }
    ++items;
    if (items > kMaxStructuredItems) too_many(source, line, TextFormat::kYaml);
    // A block scalar: its lines are text, however they are indented.
    std::size_t last = l.find_last_not_of(" \t\r");
    if (quote == 0 && flow == 0 && last != std::string_view::npos) {
      while (last > 0 && (std::isdigit(static_cast<unsigned char>(l[last])) || l[last] == '-' ||
                          l[last] == '+'))
        --last;
      if ((l[last] == '|' || l[last] == '>') && last > 0 && is_blank(l[last - 1]))
        literal_indent = columns.empty() ? 0 : columns.back();
    }
  }
}

/// JSON: brackets outside strings.
void check_json(std::string_view text, std::string_view source) {
  int depth = 0;
  bool in_string = false;
  std::size_t items = 0, line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxNestingDepth) too_deep(source, line, TextFormat::kJson);
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == ',' && ++items > kMaxStructuredItems) {
      too_many(source, line, TextFormat::kJson);
    }
  }
}

/// XML: open elements, skipping comments, CDATA, processing instructions and
/// declarations; attribute values may hold '>'.
void check_xml(std::string_view text, std::string_view source) {
  int depth = 0;
  std::size_t line = 1;
  std::size_t i = 0;
  const auto skip_to = [&](std::string_view end) {
    const std::size_t at = text.find(end, i);
    const std::size_t stop = at == std::string_view::npos ? text.size() : at + end.size();
    for (; i < stop; ++i)
      if (text[i] == '\n') ++line;
  };
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (c != '<') {
      ++i;
      continue;
    }
    const std::string_view rest = text.substr(i);
    if (rest.starts_with("<!--")) {
      skip_to("-->");
    } else if (rest.starts_with("<![CDATA[")) {
      skip_to("]]>");
    } else if (rest.starts_with("<?")) {
      skip_to("?>");
    } else if (rest.starts_with("<!")) {
      skip_to(">");
    } else {
      const bool closing = rest.starts_with("</");
      char quote = 0;
      char previous = 0;
      for (++i; i < text.size(); ++i) {
        const char t = text[i];
        if (t == '\n') ++line;
        if (quote) {
          if (t == quote) quote = 0;
        } else if (t == '"' || t == '\'') {
          quote = t;
        } else if (t == '>') {
          break;
        }
        if (!is_blank(t) && t != '\n') previous = t;
      }
      ++i;
      if (closing) --depth;
      else if (previous != '/' && ++depth > kMaxNestingDepth) too_deep(source, line, TextFormat::kXml);
    }
  }
}

}  // namespace

void check_nesting_depth(std::string_view text, std::string_view source, TextFormat format) {
  switch (format) {
    case TextFormat::kYaml: return check_yaml(text, source);
    case TextFormat::kXml: return check_xml(text, source);
    case TextFormat::kJson: return check_json(text, source);
  }
}

std::string read_structured_file(const std::filesystem::path& file, TextFormat format,
                                 std::string_view what) {
  std::error_code ec;
  PMCAL_THROW_UNLESS(!std::filesystem::is_directory(file, ec), InputError,
                     "{} '{}' is a folder, not a file", what, file.string());
  PMCAL_THROW_UNLESS(std::filesystem::exists(file, ec), InputError, "no {} '{}'", what,
                     file.string());
  if (std::filesystem::is_regular_file(file, ec)) {
    const std::uintmax_t bytes = std::filesystem::file_size(file, ec);
    PMCAL_THROW_UNLESS(ec || bytes <= kMaxStructuredFileBytes, InputError,
                       "{} '{}' has {} bytes; pmcal refuses {} files over {} MB", what,
                       file.string(), bytes, format_name(format), kMaxStructuredFileBytes >> 20);
  }
  // Read at most one byte over the bound: a device or a pipe has no size to ask first.
  std::ifstream in(file, std::ios::binary);
  PMCAL_THROW_UNLESS(in.good(), InputError, "cannot read {} '{}': {}", what, file.string(),
                     std::strerror(errno));
  std::string text;
  std::vector<char> chunk(1 << 16);
  while (in && text.size() <= kMaxStructuredFileBytes) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    text.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
  }
  PMCAL_THROW_UNLESS(!in.bad(), InputError, "error while reading {} '{}'", what, file.string());
  PMCAL_THROW_UNLESS(text.size() <= kMaxStructuredFileBytes, InputError,
                     "{} '{}' has more than {} MB; pmcal refuses larger {} files", what,
                     file.string(), kMaxStructuredFileBytes >> 20, format_name(format));
  check_nesting_depth(text, file.string(), format);
  return text;
}

}  // namespace pmcal
