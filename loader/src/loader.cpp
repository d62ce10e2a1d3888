#include "pmcal/loader/loader.hpp"

#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include <fmt/ranges.h>

#include "pmcal/core/error.hpp"

#ifndef PMCAL_PLUGIN_SUBDIR
#define PMCAL_PLUGIN_SUBDIR "lib/pmcal/plugins"
#endif
#ifndef PMCAL_DATA_SUBDIR
#define PMCAL_DATA_SUBDIR "share/pmcal"
#endif

namespace fs = std::filesystem;

namespace pmcal {

const char* to_string(PluginKind kind) {
  switch (kind) {
    case PluginKind::kMechanism: return "mechanism";
    case PluginKind::kObserver: return "observer";
    case PluginKind::kIdentifier: return "identifier";
    case PluginKind::kMethod: return "method";
  }
  return "unknown";
}

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

PluginLoader::PluginLoader(std::vector<fs::path> extra_dirs, bool use_default_path)
    : dirs_(std::move(extra_dirs)) {
  if (!use_default_path) return;
  if (const fs::path exe = executable_dir(); !exe.empty())
    dirs_.push_back((exe / ".." / PMCAL_PLUGIN_SUBDIR).lexically_normal());
#ifdef PMCAL_INSTALL_PLUGIN_DIR
  dirs_.emplace_back(PMCAL_INSTALL_PLUGIN_DIR);
#endif
  if (const char* env = std::getenv("PMCAL_PLUGIN_PATH")) {
    std::stringstream list(env);
    for (std::string dir; std::getline(list, dir, ':');)
      if (!dir.empty()) dirs_.emplace_back(dir);
  }
}

namespace {

constexpr const char* kPrefix = "pmcal_";
constexpr const char* kSuffix = ".so";

std::string file_name(PluginKind kind, const std::string& name) {
  return fmt::format("{}{}_{}{}", kPrefix, to_string(kind), name, kSuffix);
}

using Library = std::shared_ptr<void>;

/// Why `file` is not a whole ELF shared object of this machine, or "" if it is one:
/// dlopen() maps the segments the header names, and touching a page past the end of a
/// truncated file raises SIGBUS instead of returning an error.
std::string elf_defect(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fmt::format("cannot read it: {}", std::strerror(errno));
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) return fmt::format("cannot size it: {}", ec.message());
  ElfW(Ehdr) header{};
  if (!in.read(reinterpret_cast<char*>(&header), sizeof header) ||
      std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0)
    return "not an ELF file";
  if (header.e_ident[EI_CLASS] != (sizeof(void*) == 8 ? ELFCLASS64 : ELFCLASS32) ||
      header.e_phentsize != sizeof(ElfW(Phdr)))
    return "an ELF file for another word size";
  if (header.e_type != ET_DYN) return "not a shared library (ELF type is not ET_DYN)";
  if (header.e_phoff + std::uintmax_t{header.e_phnum} * sizeof(ElfW(Phdr)) > size)
    return fmt::format("truncated: its program headers end past its {} bytes", size);
  in.seekg(static_cast<std::streamoff>(header.e_phoff));
  for (int i = 0; i < header.e_phnum; ++i) {
    ElfW(Phdr) segment{};
    if (!in.read(reinterpret_cast<char*>(&segment), sizeof segment)) return "unreadable";
    if (segment.p_type == PT_LOAD && segment.p_offset + segment.p_filesz > size)
      return fmt::format("truncated: segment {} ends at byte {}, past its {} bytes", i,
                         segment.p_offset + segment.p_filesz, size);
  }
  return "";
}

Library open_library(const fs::path& file) {
  std::error_code ec;
  PMCAL_THROW_UNLESS(fs::is_regular_file(file, ec), PluginError,
                     "'{}' is not a loadable plugin library: not a regular file", file.string());
  if (const std::string defect = elf_defect(file); !defect.empty())
    throw PluginError(
        fmt::format("'{}' is not a loadable plugin library: {}", file.string(), defect));
  ::dlerror();
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = ::dlerror();
    throw PluginError(fmt::format("'{}' is not a loadable plugin library: {}", file.string(),
                                  why ? why : "unknown dlopen error"));
  }
  return Library(handle, [](void* h) { ::dlclose(h); });
}

const PluginInfo& checked_info(const Library& lib, const fs::path& file) {
  ::dlerror();
  void* symbol = ::dlsym(lib.get(), PMCAL_PLUGIN_ENTRY_SYMBOL);
  if (!symbol)
    throw PluginError(fmt::format("'{}' is not a pmcal plugin: it exports no '{}' function",
                                  file.string(), PMCAL_PLUGIN_ENTRY_SYMBOL));
  using Entry = const PluginInfo* (*)();
  const PluginInfo* info = reinterpret_cast<Entry>(symbol)();
  PMCAL_THROW_UNLESS(info != nullptr, PluginError,
                     "'{}' is not a pmcal plugin: its entry point returned no plugin info",
                     file.string());
  PMCAL_THROW_UNLESS(info->info_size == sizeof(PluginInfo) && info->info_align == alignof(PluginInfo),
                     PluginError,
                     "'{}' was built against an incompatible pmcal: its plugin info has size {} and "
                     "alignment {}, this pmcal expects {} and {}; rebuild the plugin",
                     file.string(), info->info_size, info->info_align, sizeof(PluginInfo),
                     alignof(PluginInfo));
  PMCAL_THROW_UNLESS(info->abi_version == kPluginAbiVersion, PluginError,
                     "'{}' was built against pmcal plugin ABI {}, this pmcal has ABI {}; rebuild "
                     "the plugin against this pmcal",
                     file.string(), info->abi_version, kPluginAbiVersion);
  PMCAL_THROW_UNLESS(info->api_version <= kPluginApiVersion, PluginError,
                     "'{}' needs pmcal plugin API {}, this pmcal provides API {}; upgrade pmcal",
                     file.string(), info->api_version, kPluginApiVersion);
  PMCAL_THROW_UNLESS(info->name && info->version && info->create, PluginError,
                     "'{}' is not a valid pmcal plugin: its info lacks a name, version or factory",
                     file.string());
  return *info;
}

}  // namespace

PluginRecord PluginLoader::inspect(const fs::path& file) {
  const Library lib = open_library(file);
  const PluginInfo& info = checked_info(lib, file);
  // load() finds a plugin by its file name: a mismatch would list an unloadable name.
  PMCAL_THROW_UNLESS(file.filename() == file_name(info.kind, info.name), PluginError,
                     "'{}' declares the {} plugin '{}', whose file would be named {}",
                     file.string(), to_string(info.kind), info.name,
                     file_name(info.kind, info.name));
  return {info.kind, info.name, info.version, info.description ? info.description : "", file};
}

std::vector<PluginRecord> PluginLoader::list(std::vector<std::string>* problems) const {
  std::vector<PluginRecord> records;
  std::set<std::pair<PluginKind, std::string>> seen;
  for (const fs::path& dir : dirs_) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const std::string fname = entry.path().filename().string();
      if (fname.starts_with(kPrefix) && fname.ends_with(kSuffix)) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      try {
        PluginRecord record = inspect(file);
        if (seen.insert({record.kind, record.name}).second) records.push_back(std::move(record));
      } catch (const PluginError& e) {
        if (problems) problems->push_back(e.what());
      }
    }
  }
  return records;
}

std::optional<fs::path> PluginLoader::find(PluginKind kind, const std::string& name) const {
  const std::string wanted = file_name(kind, name);
  for (const fs::path& dir : dirs_) {
    std::error_code ec;
    if (fs::exists(dir / wanted, ec)) return dir / wanted;
  }
  return std::nullopt;
}

std::shared_ptr<const PluginObject> PluginLoader::load(PluginKind kind, const std::string& name) const {
  const std::string wanted = file_name(kind, name);
  if (const std::optional<fs::path> found = find(kind, name)) {
    const fs::path& file = *found;
    const Library lib = open_library(file);
    const PluginInfo& info = checked_info(lib, file);
    PMCAL_THROW_UNLESS(info.kind == kind && name == info.name, PluginError,
                       "'{}' should hold the {} plugin '{}' but declares the {} plugin '{}'",
                       file.string(), to_string(kind), name, to_string(info.kind), info.name);
    PluginObject* object = nullptr;
    try {
      object = info.create();
    } catch (const std::exception& e) {
      throw PluginError(fmt::format("the factory of {} plugin '{}' ({}) threw: {}",
                                    to_string(kind), name, file.string(), e.what()));
    } catch (...) {
      throw PluginError(fmt::format("the factory of {} plugin '{}' ({}) threw a non-standard exception",
                                    to_string(kind), name, file.string()));
    }
    PMCAL_THROW_UNLESS(object != nullptr, PluginError,
                       "the factory of {} plugin '{}' ({}) returned no object", to_string(kind),
                       name, file.string());
    // The object keeps its library loaded; its deleter runs before the library closes.
    return std::shared_ptr<const PluginObject>(object, [lib](const PluginObject* p) { delete p; });
  }
  std::vector<std::string> available;
  for (const auto& record : list())
    if (record.kind == kind) available.push_back(record.name);
  std::vector<std::string> searched;
  for (const auto& dir : dirs_) searched.push_back(dir.string());
  throw PluginError(fmt::format(
      "no {} plugin named '{}' (looked for {} in: {}); available {}s: {}", to_string(kind), name,
      wanted, searched.empty() ? "no folder" : fmt::format("{}", fmt::join(searched, ", ")),
      to_string(kind), available.empty() ? "none" : fmt::format("{}", fmt::join(available, ", "))));
}

std::shared_ptr<const MechanismModel> PluginLoader::load_mechanism(const std::string& name) const {
  auto model = std::dynamic_pointer_cast<const MechanismModel>(load(PluginKind::kMechanism, name));
  PMCAL_THROW_UNLESS(model != nullptr, PluginError,
                     "mechanism plugin '{}' built an object that is not a MechanismModel", name);
  return model;
}

namespace {

/// `dir` with as many trailing components removed as `subdir` has.
fs::path up_by(fs::path dir, const fs::path& subdir) {
  for (auto it = subdir.begin(); it != subdir.end(); ++it) dir = dir.parent_path();
  return dir;
}

}  // namespace

std::vector<fs::path> mechanism_data_dirs(const PluginLoader& loader, const std::string& name) {
  const fs::path package = fs::path(PMCAL_DATA_SUBDIR) / "mechanisms" / name;
  std::vector<fs::path> dirs;
  if (const auto plugin = loader.find(PluginKind::kMechanism, name)) {
    const fs::path prefix = up_by(fs::absolute(*plugin).lexically_normal().parent_path(),
                                  PMCAL_PLUGIN_SUBDIR);
    dirs.push_back(prefix / package);
  }
#ifdef PMCAL_INSTALL_PREFIX
  const fs::path installed = fs::path(PMCAL_INSTALL_PREFIX) / package;
  if (std::find(dirs.begin(), dirs.end(), installed) == dirs.end()) dirs.push_back(installed);
#endif
  return dirs;
}

std::optional<fs::path> mechanism_data_dir(const PluginLoader& loader, const std::string& name) {
  for (const fs::path& dir : mechanism_data_dirs(loader, name)) {
    std::error_code ec;
    if (fs::is_directory(dir, ec)) return dir;
  }
  return std::nullopt;
}

std::optional<fs::path> mechanism_data_file(const PluginLoader& loader, const std::string& name,
                                            const std::string& file) {
  // The first folder that exists is the package: a file missing there is missing,
  // not looked up in another install's package of the same name.
  const std::optional<fs::path> dir = mechanism_data_dir(loader, name);
  std::error_code ec;
  if (dir && fs::is_regular_file(*dir / file, ec)) return *dir / file;
  return std::nullopt;
}

std::string missing_mechanism_file(const PluginLoader& loader, const std::string& name,
                                   const std::string& file) {
  if (const std::optional<fs::path> dir = mechanism_data_dir(loader, name))
    return fmt::format("mechanism '{}' ships no {} (looked for {})", name, file,
                       (*dir / file).string());
  std::vector<std::string> looked;
  for (const fs::path& dir : mechanism_data_dirs(loader, name))
    looked.push_back((dir / file).string());
  return fmt::format("mechanism '{}' ships no {} (no package folder; looked for {}{})", name,
                     file, looked.empty() ? "nothing" : fmt::format("{}", fmt::join(looked, ", ")),
                     loader.find(PluginKind::kMechanism, name) ? "" : "; no such mechanism plugin");
}

fs::path pmcal_data_file(const fs::path& relative) {
  std::vector<fs::path> candidates;
  if (const fs::path exe = executable_dir(); !exe.empty())
    candidates.push_back((exe.parent_path() / PMCAL_DATA_SUBDIR / relative).lexically_normal());
#ifdef PMCAL_INSTALL_PREFIX
  candidates.push_back(fs::path(PMCAL_INSTALL_PREFIX) / PMCAL_DATA_SUBDIR / relative);
#endif
  std::vector<std::string> looked;
  for (const fs::path& file : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(file, ec)) return file;
    looked.push_back(file.string());
  }
  throw InputError(fmt::format("pmcal's data file {} was not found (looked for {})",
                               relative.string(), fmt::join(looked, ", ")));
}

}  // namespace pmcal
