// Finds and loads plugins by kind and name from a search path.
//
// Search path, in order: the folders given to the loader, the install's plugin
// folder (relative to the running executable: <exe>/../lib/pmcal/plugins, which
// is also where the build tree puts them), then each folder of PMCAL_PLUGIN_PATH
// (colon separated). A plugin of kind K and name N is the file pmcal_K_N.so.
//
// A mechanism's package data (its scene.yaml, experiment.yaml, report.yaml) lives in
// share/pmcal/mechanisms/<name>/ of the prefix its plugin was installed to; the build
// tree mirrors that layout (docs/adding_a_mechanism.md).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/plugin.hpp"

namespace pmcal {

/// A plugin found on the search path, as `pmcal plugins` lists it.
struct PluginRecord {
  PluginKind kind;
  std::string name;
  std::string version;
  std::string description;
  std::filesystem::path path;
};

class PluginLoader {
 public:
  /// `extra_dirs` are searched first. `use_default_path`: add the install folder
  /// and PMCAL_PLUGIN_PATH.
  explicit PluginLoader(std::vector<std::filesystem::path> extra_dirs = {},
                        bool use_default_path = true);

  const std::vector<std::filesystem::path>& search_path() const { return dirs_; }

  /// Every valid plugin on the search path (first found wins for a kind and name),
  /// and, in `problems`, one line for each file that looks like a plugin but is not.
  std::vector<PluginRecord> list(std::vector<std::string>* problems = nullptr) const;

  /// Loads a mechanism model. The library stays loaded while the model lives.
  /// Throws PluginError, whose message names the failing stage.
  std::shared_ptr<const MechanismModel> load_mechanism(const std::string& name) const;

  /// Loads the plugin of `kind` and `name` and builds its object; the library stays
  /// loaded while the object lives. Throws PluginError naming the failing stage.
  std::shared_ptr<const PluginObject> load(PluginKind kind, const std::string& name) const;

  /// The file that load(kind, name) would open (the first on the search path), if any.
  std::optional<std::filesystem::path> find(PluginKind kind, const std::string& name) const;

  /// Opens one plugin file and checks its info; throws PluginError on any failure.
  static PluginRecord inspect(const std::filesystem::path& file);

 private:
  std::vector<std::filesystem::path> dirs_;
};

/// Folder of the running executable (from /proc/self/exe); empty if unknown.
std::filesystem::path executable_dir();

/// Where the package folder of mechanism `name` may be, in order: relative to the
/// plugin file `loader` would load (<plugin dir>/../../../share/pmcal/mechanisms/<name>
/// for plugins in <prefix>/lib/pmcal/plugins), then this pmcal's install prefix.
std::vector<std::filesystem::path> mechanism_data_dirs(const PluginLoader& loader,
                                                       const std::string& name);
/// The first of mechanism_data_dirs() that exists, if any.
std::optional<std::filesystem::path> mechanism_data_dir(const PluginLoader& loader,
                                                        const std::string& name);
/// The file `file` (e.g. "scene.yaml") of mechanism `name`'s package, if it ships one.
std::optional<std::filesystem::path> mechanism_data_file(const PluginLoader& loader,
                                                         const std::string& name,
                                                         const std::string& file);
/// InputError text for a package file not found: which file, where it was looked for.
std::string missing_mechanism_file(const PluginLoader& loader, const std::string& name,
                                   const std::string& file);

/// pmcal's own data file `relative` (e.g. "experiments/default.yaml"): under
/// <exe>/../share/pmcal (the build tree and an install), then the install prefix's
/// share/pmcal. Throws InputError naming the places looked in if there is none.
std::filesystem::path pmcal_data_file(const std::filesystem::path& relative);

}  // namespace pmcal
