#include "pmcal/identification/error_term.hpp"

#include "pmcal/core/error.hpp"

namespace pmcal {

ErrorTerm::~ErrorTerm() = default;

std::shared_ptr<const ErrorTerm> load_error_term(const PluginLoader& loader, const std::string& name) {
  auto term = std::dynamic_pointer_cast<const ErrorTerm>(loader.load(PluginKind::kIdentifier, name));
  PMCAL_THROW_UNLESS(term != nullptr, PluginError,
                     "identifier plugin '{}' built an object that is not an ErrorTerm", name);
  return term;
}

std::vector<std::shared_ptr<const ErrorTerm>> load_terms(const PluginLoader& loader,
                                                          const std::string& method) {
  const std::string spec = method == "joint" ? "ikm+legs" : method;
  std::vector<std::shared_ptr<const ErrorTerm>> terms;
  std::size_t start = 0;
  while (start <= spec.size()) {
    const std::size_t plus = spec.find('+', start);
    const std::string name = spec.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    PMCAL_THROW_UNLESS(!name.empty(), InputError, "method '{}' has an empty term", method);
    terms.push_back(load_error_term(loader, name));
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return terms;
}

}  // namespace pmcal
