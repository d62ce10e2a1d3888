// The plugin boundary. A plugin is a shared library that exports exactly one
// extern "C" function, `pmcal_plugin_entry`, returning a PluginInfo. The loader
// checks the info before it calls anything else (see loader.hpp).
#pragma once

#include <cstdint>

#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/plugin_object.hpp"

namespace pmcal {

/// Bumped on any change that breaks plugins built against an older pmcal.
/// 2: Observer::measures(); strokes in the geometry (ParameterSet::strokes()), not in
///    ikm()/dkm(); MechanismModel::ikm's dq/dX, leg_jacobian and base_axis_x.
/// 3: MechanismModel::parallel_rod_groups(); ObserverReport::objects.
inline constexpr std::uint32_t kPluginAbiVersion = 3;
/// Bumped on additive changes; a plugin needing a newer API than the host is refused.
inline constexpr std::uint32_t kPluginApiVersion = 2;  // 2: PluginKind::kMethod

enum class PluginKind : std::uint32_t { kMechanism = 1, kObserver = 2, kIdentifier = 3, kMethod = 4 };
const char* to_string(PluginKind kind);

/// What a plugin tells the loader. `info_size` and `info_align` come first so
/// that a host can check them before it reads any other field.
struct PluginInfo {
  std::uint32_t info_size;
  std::uint32_t info_align;
  std::uint32_t abi_version;
  std::uint32_t api_version;  ///< the API version the plugin needs at least
  PluginKind kind;
  const char* name;
  const char* version;
  const char* description;
  /// Builds the plugin's object (a MechanismModel for kind kMechanism, an
  /// ErrorTerm for kIdentifier, a Method for kMethod), owned by the caller. May throw; the loader reports it.
  PluginObject* (*create)();
};

}  // namespace pmcal

#define PMCAL_PLUGIN_ENTRY_SYMBOL "pmcal_plugin_entry"

#if defined(_WIN32)
#define PMCAL_PLUGIN_EXPORT extern "C" __declspec(dllexport)
#else
#define PMCAL_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))
#endif

/// Exports a mechanism plugin whose object is `new ModelType()`.
#define PMCAL_MECHANISM_PLUGIN(ModelType, NAME, VERSION, DESCRIPTION)                          \
  PMCAL_PLUGIN_EXPORT const ::pmcal::PluginInfo* pmcal_plugin_entry() {                        \
    static const ::pmcal::PluginInfo info{                                                    \
        sizeof(::pmcal::PluginInfo),                                                          \
        alignof(::pmcal::PluginInfo),                                                         \
        ::pmcal::kPluginAbiVersion,                                                           \
        ::pmcal::kPluginApiVersion,                                                           \
        ::pmcal::PluginKind::kMechanism,                                                      \
        NAME,                                                                                 \
        VERSION,                                                                              \
        DESCRIPTION,                                                                          \
        []() -> ::pmcal::PluginObject* { return static_cast<::pmcal::MechanismModel*>(new ModelType()); }}; \
    return &info;                                                                             \
  }
