#include "pmcal/identification/method.hpp"

#include <algorithm>

#include <fmt/ranges.h>

#include "pmcal/core/error.hpp"
#include "pmcal/identification/calibrate.hpp"
#include "pmcal/identification/error_term.hpp"

namespace pmcal {

Method::~Method() = default;

bool Method::supports(const MechanismModel& model) const {
  const std::vector<std::string> names = mechanisms();
  return names.empty() || std::find(names.begin(), names.end(), model.name()) != names.end();
}

void Method::check_supports(const MechanismModel& model) const {
  PMCAL_THROW_UNLESS(supports(model), InputError,
                     "method '{}' supports the mechanism(s) {} only, not '{}'", name(),
                     fmt::join(mechanisms(), ", "), model.name());
}

namespace {

/// One least-squares problem over the residual blocks of one or more error terms.
class MixtureMethod final : public Method {
 public:
  MixtureMethod(std::string name, std::vector<std::shared_ptr<const ErrorTerm>> terms)
      : name_(std::move(name)), terms_(std::move(terms)) {}
  std::string name() const override { return name_; }
  bool gives_covariance() const override { return true; }
  MethodResult run(const MechanismModel& model, const ParameterSet& nominal,
                   const std::vector<Sample>& samples, const MethodOptions& options) const override {
    MethodResult r;
    Setup setup;
    if (options.checked) {
      CalibrationReport report = calibrate(model, nominal, samples, terms_, options.identify);
      r.method = report.method;
      r.poses = report.poses;
      r.identification = std::move(report.identification);
      setup = report.setup;
    } else {
      for (const auto& t : terms_) r.method += (r.method.empty() ? "" : "+") + t->name();
      r.poses = static_cast<int>(select(samples, sets::kIdentification).size());
      r.identification = identify_terms(model, nominal, samples, terms_, options.identify, &setup);
    }
    r.setup = setup;
    r.geometry = r.identification->geometry;
    for (const std::size_t k : r.identification->estimated)
      r.estimated.push_back(r.geometry.info()[k].name);
    r.diagnostics = {{"variance_factor", r.identification->variance_factor},
                     {"final_cost", r.identification->final_cost}};
    return r;
  }

 private:
  std::string name_;
  std::vector<std::shared_ptr<const ErrorTerm>> terms_;
};

bool has_method_plugin(const PluginLoader& loader, const std::string& name) {
  for (const auto& dir : loader.search_path()) {
    std::error_code ec;
    if (std::filesystem::exists(dir / fmt::format("pmcal_method_{}.so", name), ec)) return true;
  }
  return false;
}

std::shared_ptr<const Method> as_method(std::shared_ptr<const PluginObject> object,
                                        const std::string& name) {
  auto method = std::dynamic_pointer_cast<const Method>(std::move(object));
  PMCAL_THROW_UNLESS(method != nullptr, PluginError,
                     "method plugin '{}' built an object that is not a Method", name);
  return method;
}

}  // namespace

std::shared_ptr<const Method> load_method(const PluginLoader& loader, const std::string& name) {
  if (has_method_plugin(loader, name)) return as_method(loader.load(PluginKind::kMethod, name), name);
  return std::make_shared<MixtureMethod>(name, load_terms(loader, name));
}

std::vector<std::shared_ptr<const Method>> method_plugins_for(const PluginLoader& loader,
                                                              const MechanismModel& model) {
  std::vector<std::shared_ptr<const Method>> out;
  for (const PluginRecord& record : loader.list())
    if (record.kind == PluginKind::kMethod) {
      auto method = as_method(loader.load(PluginKind::kMethod, record.name), record.name);
      if (method->supports(model)) out.push_back(std::move(method));
    }
  return out;
}

}  // namespace pmcal
