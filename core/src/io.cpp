#include "pmcal/core/io.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "pmcal/core/error.hpp"

namespace pmcal {

std::string read_text_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  PMCAL_THROW_UNLESS(in.good(), InputError, "cannot read '{}': {}", file.string(),
                     std::strerror(errno));
  std::ostringstream content;
  content << in.rdbuf();
  PMCAL_THROW_UNLESS(!in.bad(), InputError, "error while reading '{}'", file.string());
  return content.str();
}

void write_file_atomically(const std::filesystem::path& file, std::string_view content) {
  const std::filesystem::path tmp =
      file.parent_path() / fmt::format(".{}.tmp{}", file.filename().string(), ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    PMCAL_THROW_UNLESS(out.good(), InputError, "cannot write '{}': {}", file.string(),
                       std::strerror(errno));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out.good()) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw InputError(fmt::format("cannot write '{}': {}", file.string(), std::strerror(errno)));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(fmt::format("cannot write '{}': {}", file.string(), ec.message()));
  }
}

std::string format_double(double value) { return fmt::format("{}", value); }

}  // namespace pmcal
