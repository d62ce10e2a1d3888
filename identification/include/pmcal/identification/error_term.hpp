// An error function of the calibration, as a plugin: it turns recorded samples
// into residual blocks (identify.hpp). The built-in terms are jacobian, ikm and
// legs (identification/plugins/); a method is one term or a mixture of several.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pmcal/identification/frame_terms.hpp"
#include "pmcal/identification/identify.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/core/plugin.hpp"

namespace pmcal {

/// What a term is built from.
struct TermContext {
  const MechanismModel& model;
  Eigen::VectorXd xi;                 ///< where the weights are linearised: the start geometry
  const std::vector<Sample>& all;     ///< every recorded sample (for sets such as the base axes)
  FrameUnknowns unknowns;             ///< the camera pose and board offset, shared by all terms
};

class ErrorTerm : public PluginObject {
 public:
  ~ErrorTerm() override;
  virtual std::string name() const = 0;
  /// Whether it reads board poses, and leg lines, of the identification samples.
  virtual bool uses_boards() const = 0;
  virtual bool uses_legs() const = 0;
  /// Its residual blocks over `samples`. Throws InputError if the data lack what it needs.
  virtual std::vector<ResidualBlock> blocks(const TermContext& context,
                                            const std::vector<const Sample*>& samples) const = 0;
};

/// Loads the identifier plugin `name` (file pmcal_identifier_<name>.so).
std::shared_ptr<const ErrorTerm> load_error_term(const PluginLoader& loader, const std::string& name);

/// The terms of an error-term method (method.hpp): "joint" is ikm + legs, "a+b" a
/// mixture, otherwise one term.
std::vector<std::shared_ptr<const ErrorTerm>> load_terms(const PluginLoader& loader,
                                                         const std::string& method);

}  // namespace pmcal

/// Exports an identifier plugin whose object is `new TermType()`.
#define PMCAL_IDENTIFIER_PLUGIN(TermType, NAME, VERSION, DESCRIPTION)                          \
  PMCAL_PLUGIN_EXPORT const ::pmcal::PluginInfo* pmcal_plugin_entry() {                        \
    static const ::pmcal::PluginInfo info{                                                    \
        sizeof(::pmcal::PluginInfo), alignof(::pmcal::PluginInfo), ::pmcal::kPluginAbiVersion, \
        ::pmcal::kPluginApiVersion,  ::pmcal::PluginKind::kIdentifier, NAME, VERSION,          \
        DESCRIPTION,                                                                          \
        []() -> ::pmcal::PluginObject* { return static_cast<::pmcal::ErrorTerm*>(new TermType()); }}; \
    return &info;                                                                             \
  }
