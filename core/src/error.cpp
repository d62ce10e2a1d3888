#include "pmcal/core/error.hpp"
#include "pmcal/core/plugin_object.hpp"

namespace pmcal {
// Out-of-line destructors anchor the vtables and type information in the
// framework library, so that an error thrown inside a plugin is caught by type
// in the host.
Error::~Error() = default;
InputError::~InputError() = default;
WorkspaceError::~WorkspaceError() = default;
PluginError::~PluginError() = default;
NumericalError::~NumericalError() = default;
PluginObject::~PluginObject() = default;
}  // namespace pmcal
