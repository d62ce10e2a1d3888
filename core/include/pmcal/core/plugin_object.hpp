// The common base of everything a plugin builds, so that the host can own and
// delete plugin objects without knowing their kind.
#pragma once

namespace pmcal {

class PluginObject {
 public:
  virtual ~PluginObject();
};

}  // namespace pmcal
