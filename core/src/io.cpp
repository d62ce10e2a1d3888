#include "pmcal/core/io.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "pmcal/core/error.hpp"
#include "pmcal/core/interrupt.hpp"

namespace pmcal {

namespace fs = std::filesystem;

namespace {
/// PMCAL_FAIL_WRITE=k: the k-th write of the process fails (0: none).
int failing_write() {
  static const int k = [] {
    const char* env = std::getenv("PMCAL_FAIL_WRITE");
    return env ? std::atoi(env) : 0;
  }();
  return k;
}
std::atomic<int> g_writes{0};
}  // namespace

std::string read_text_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  PMCAL_THROW_UNLESS(in.good(), InputError, "cannot read '{}': {}", file.string(),
                     std::strerror(errno));
  std::ostringstream content;
  content << in.rdbuf();
  PMCAL_THROW_UNLESS(!in.bad(), InputError, "error while reading '{}'", file.string());
  return content.str();
}

void write_file_atomically(const fs::path& file, std::string_view content) {
  if (const int k = failing_write(); k > 0 && ++g_writes == k)
    throw InputError(fmt::format("cannot write '{}': {} (PMCAL_FAIL_WRITE={})", file.string(),
                                 std::strerror(ENOSPC), k));
  const fs::path tmp =
      file.parent_path() / fmt::format(".{}.tmp{}", file.filename().string(), ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    PMCAL_THROW_UNLESS(out.good(), InputError, "cannot write '{}': {}", file.string(),
                       std::strerror(errno));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out.good()) {
      const int error = errno;
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw InputError(fmt::format("cannot write '{}': {}", file.string(), std::strerror(error)));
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

OutputTransaction::OutputTransaction(const fs::path& target, OutputOptions options)
    : display_(target), options_(std::move(options)) {
  const std::string& what = options_.what;
  PMCAL_THROW_UNLESS(!target.empty(), InputError, "the {} path is empty", what);
  std::error_code ec;
  target_ = fs::weakly_canonical(fs::absolute(target), ec);
  PMCAL_THROW_UNLESS(!ec, InputError, "{} '{}': {}", what, target.string(), ec.message());
  if (target_.filename().empty()) target_ = target_.parent_path();
  // weakly_canonical leaves a dangling symbolic link as it is: renaming onto it would fail last.
  PMCAL_THROW_UNLESS(!fs::is_symlink(target_), InputError,
                     "{} '{}' is a symbolic link to '{}', which does not exist: remove the link "
                     "or create what it points to",
                     what, target.string(), fs::read_symlink(target_, ec).string());
  PMCAL_THROW_UNLESS(target_.has_parent_path() && target_ != target_.root_path(), InputError,
                     "{} '{}': cannot replace the root folder", what, target.string());
  const fs::path parent = target_.parent_path();
  // The folder as it is resolved (through symbolic links), as the user wrote it if the same.
  const fs::path written = fs::absolute(display_).parent_path();
  const fs::path shown_parent =
      written.lexically_normal() == parent.lexically_normal() && display_.has_parent_path()
          ? display_.parent_path()
          : parent;
  PMCAL_THROW_UNLESS(fs::exists(parent), InputError,
                     "{} '{}': its folder '{}' does not exist (pmcal creates the {}, not the "
                     "folders above it)",
                     what, target.string(), shown_parent.string(), what);
  PMCAL_THROW_UNLESS(fs::is_directory(parent), InputError, "{} '{}': '{}' is not a folder", what,
                     target.string(), shown_parent.string());
  if (options_.kind == OutputKind::kFolder) {
    PMCAL_THROW_UNLESS(!fs::exists(target_) || fs::is_directory(target_), InputError,
                       "{} '{}' exists and is not a folder; the {} is a folder", what,
                       target.string(), what);
    PMCAL_THROW_UNLESS(
        !fs::is_directory(target_) || options_.marker.empty() || fs::is_empty(target_) ||
            fs::exists(target_ / options_.marker),
        InputError,
        "{} '{}' is a folder that holds no {} (no {}); pmcal replaces a previous {} whole and "
        "does not delete other files: give a new or an empty folder",
        what, target.string(), what, options_.marker, what);
  } else {
    PMCAL_THROW_UNLESS(!fs::is_directory(target_), InputError,
                       "{} '{}' is a folder; give a file name, e.g. '{}'", what, target.string(),
                       (display_ / "result.yaml").string());
  }
  staging_ = parent / fmt::format(".{}.partial", target_.filename().string());
  lock();
}

void OutputTransaction::lock() {
  const std::string shown = display_.string();
  for (int attempt = 0; attempt < 5; ++attempt) {
    const bool created = ::mkdir(staging_.c_str(), 0777) == 0;
    if (!created && errno != EEXIST)
      throw InputError(fmt::format("{} '{}': cannot write in its folder '{}': {}", options_.what,
                                   shown, staging_.parent_path().string(), std::strerror(errno)));
    const int fd = ::open(staging_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0 && errno == ENOENT) continue;  // removed meanwhile by the run that held it
    PMCAL_THROW_UNLESS(fd >= 0, InputError, "{} '{}': '{}' is in the way ({}); remove it",
                       options_.what, shown, staging_.string(), std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      throw InputError(fmt::format(
          "{} '{}': another pmcal run is writing it (it holds '{}'); wait for it to end or give "
          "another output",
          options_.what, shown, staging_.string()));
    }
    // The folder locked must still be the one at staging_ (not one renamed into place).
    struct stat held {
    }, now{};
    if (::fstat(fd, &held) != 0 || ::stat(staging_.c_str(), &now) != 0 ||
        held.st_ino != now.st_ino || held.st_dev != now.st_dev) {
      ::close(fd);
      continue;
    }
    fd_ = fd;
    if (!created) {  // left by a killed or interrupted run
      if (options_.keep_partial) {
        resumed_ = !fs::is_empty(staging_);
      } else {
        for (const auto& entry : fs::directory_iterator(staging_)) fs::remove_all(entry.path());
      }
    }
    return;
  }
  throw InputError(fmt::format("{} '{}': its staging folder '{}' keeps changing (another run?)",
                               options_.what, shown, staging_.string()));
}

void OutputTransaction::write(const fs::path& name, std::string_view content) const {
  write_file_atomically(staging_ / name, content);
}

void OutputTransaction::commit() {
  assert(!committed_ && fd_ >= 0);
  throw_if_interrupted();
  const auto fail = [&](const fs::path& from, const fs::path& to, int error) {
    throw InputError(fmt::format("{} '{}': cannot rename '{}' to '{}': {}", options_.what,
                                 display_.string(), from.string(), to.string(),
                                 std::strerror(error)));
  };
  if (options_.kind == OutputKind::kFolder) {
    if (!fs::exists(target_)) {
      if (std::rename(staging_.c_str(), target_.c_str()) != 0) fail(staging_, target_, errno);
    } else {
      const fs::path old = staging_.parent_path() /
                           fmt::format(".{}.old{}", target_.filename().string(), ::getpid());
      if (::renameat2(AT_FDCWD, target_.c_str(), AT_FDCWD, staging_.c_str(), RENAME_EXCHANGE) ==
          0) {
        std::rename(staging_.c_str(), old.c_str());  // the previous output, aside
      } else {  // a file system without RENAME_EXCHANGE: two renames
        if (std::rename(target_.c_str(), old.c_str()) != 0) fail(target_, old, errno);
        if (std::rename(staging_.c_str(), target_.c_str()) != 0) {
          const int error = errno;
          std::rename(old.c_str(), target_.c_str());
          fail(staging_, target_, error);
        }
      }
      std::error_code ignored;
      fs::remove_all(old, ignored);
    }
  } else {
    std::vector<fs::path> names;
    for (const auto& entry : fs::directory_iterator(staging_)) {
      names.push_back(entry.path().filename());
      const fs::path to = target_.parent_path() / names.back();
      PMCAL_THROW_UNLESS(!fs::is_directory(to), InputError,
                         "{} '{}': '{}' is a folder, where pmcal writes a file", options_.what,
                         display_.string(), to.string());
    }
    std::sort(names.begin(), names.end());
    std::stable_partition(names.begin(), names.end(),
                          [&](const fs::path& n) { return n != target_.filename(); });
    for (const fs::path& name : names) {
      const fs::path to = target_.parent_path() / name;
      if (std::rename((staging_ / name).c_str(), to.c_str()) != 0) fail(staging_ / name, to, errno);
    }
    std::error_code ignored;
    fs::remove(staging_, ignored);
  }
  committed_ = true;
  ::close(fd_);
  fd_ = -1;
}

OutputTransaction::~OutputTransaction() {
  if (!committed_ && !keep_) {
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
  }
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace pmcal
