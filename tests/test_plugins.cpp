// The plugin loader: one deliberately broken plugin per failure stage
// (tests/broken_plugins), the real mechanism plugins, and the search path.
#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "pmcal/core/error.hpp"
#include "pmcal/loader/loader.hpp"
// Header-only kernel, to compare a loaded model with the same model built in-process.
#include "i4_kernel.hpp"
#include "pmcal_catch.hpp"

using Catch::Matchers::Contains;

namespace {

std::vector<std::string> names_of(const std::vector<pmcal::PluginRecord>& records) {
  std::vector<std::string> names;
  for (const auto& r : records) names.push_back(r.name);
  std::sort(names.begin(), names.end());
  return names;
}

// The message of the PluginError that loading `name` throws; fails if none is thrown.
std::string load_error(const pmcal::PluginLoader& loader, const std::string& name) {
  try {
    loader.load_mechanism(name);
  } catch (const pmcal::PluginError& e) {
    return e.what();
  }
  FAIL("loading '" << name << "' threw no PluginError");
  return {};
}

pmcal::PluginLoader broken_loader() {
  return pmcal::PluginLoader({PMCAL_TEST_BROKEN_PLUGIN_DIR}, false);
}

}  // namespace

TEST_CASE("each broken plugin fails at its own stage, with a message naming it") {
  const pmcal::PluginLoader loader = broken_loader();
  struct Case {
    const char* name;
    const char* stage;
  };
  const Case cases[] = {
      {"noentry", "exports no 'pmcal_plugin_entry'"},
      {"noinfo", "returned no plugin info"},
      {"badsize", "size"},
      {"badabi", "ABI"},
      {"badapi", "API"},
      {"nofactory", "lacks a name, version or factory"},
      {"throws", "threw"},
      {"nullfactory", "returned no object"},
      {"notalib", "not a loadable"},
      {"misnamed", "declares"},
  };
  for (const Case& c : cases) {
    SECTION(c.name) {
      const std::string what = load_error(loader, c.name);
      CHECK_THAT(what, Contains(std::string("pmcal_mechanism_") + c.name + ".so"));
      CHECK_THAT(what, Contains(c.stage));
    }
  }
  SECTION("details") {
    CHECK_THAT(load_error(loader, "badsize"), Contains("rebuild the plugin"));
    CHECK_THAT(load_error(loader, "badabi"),
               Contains(fmt::format("ABI {}, this pmcal has ABI {}", pmcal::kPluginAbiVersion + 1,
                                    pmcal::kPluginAbiVersion)));
    CHECK_THAT(load_error(loader, "badapi"),
               Contains(fmt::format("needs pmcal plugin API {}", pmcal::kPluginApiVersion + 1)));
    // The factory's own message is passed on.
    CHECK_THAT(load_error(loader, "throws"), Contains("the factory refuses to build"));
    CHECK_THAT(load_error(loader, "misnamed"), Contains("'other'"));
  }
}

TEST_CASE("the good plugin loads, also after failed loads, and its model works") {
  const pmcal::PluginLoader loader = broken_loader();
  for (const char* name : {"noentry", "badabi", "throws", "notalib"})
    CHECK_THROWS_AS(loader.load_mechanism(name), pmcal::PluginError);
  const auto model = loader.load_mechanism("ok");
  REQUIRE(model);
  const pmcal::i4::I4Model direct;
  const Eigen::VectorXd xi = direct.nominal().values();
  const Eigen::Vector4d X(0.75, 0, -0.6, 0);
  CHECK(model->ikm(xi, X).isApprox(direct.ikm(xi, X), 1e-15));
}

TEST_CASE("an unknown plugin name lists the available ones") {
  const pmcal::PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  const std::string what = load_error(loader, "nosuch");
  CHECK_THAT(what, Contains("'nosuch'"));
  CHECK_THAT(what, Contains("pmcal_mechanism_nosuch.so"));
  CHECK_THAT(what, Contains(PMCAL_TEST_PLUGIN_DIR));
  CHECK_THAT(what, Contains("i4"));
  CHECK_THAT(what, Contains("gough"));
  CHECK_THAT(what, Contains("h4"));
}

TEST_CASE("list() over the real plugins") {
  const pmcal::PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
  std::vector<std::string> problems;
  const auto records = loader.list(&problems);
  CHECK(problems.empty());
  // The built-in mechanisms, observers, identifiers (error terms) and methods, each under its own kind.
  std::vector<std::string> kinds_and_names;
  for (const auto& r : records) kinds_and_names.push_back(std::string(pmcal::to_string(r.kind)) + ":" + r.name);
  std::sort(kinds_and_names.begin(), kinds_and_names.end());
  CHECK(kinds_and_names == std::vector<std::string>{"identifier:ikm", "identifier:jacobian", "identifier:legs",
                                                    "mechanism:gough", "mechanism:h4", "mechanism:i4",
                                                    "method:legs4", "observer:board", "observer:legs"});
  for (const auto& r : records) {
    CHECK_FALSE(r.version.empty());
    CHECK_FALSE(r.description.empty());
    CHECK(r.path.filename() == std::string("pmcal_") + pmcal::to_string(r.kind) + "_" + r.name + ".so");
  }
}

TEST_CASE("list() over the broken plugins") {
  const pmcal::PluginLoader loader = broken_loader();
  std::vector<std::string> problems;
  const auto records = loader.list(&problems);
  // list() checks each file's info but runs no factory: the plugins whose factory
  // fails are listed, and only load_mechanism() reports them.
  CHECK(names_of(records) == std::vector<std::string>{"nullfactory", "ok", "throws"});
  // One problem per file that is not a valid plugin.
  REQUIRE(problems.size() == 8);
  for (const char* name :
       {"noentry", "noinfo", "badsize", "badabi", "badapi", "nofactory", "notalib", "misnamed"}) {
    const std::string file = std::string("pmcal_mechanism_") + name + ".so";
    CHECK(std::count_if(problems.begin(), problems.end(), [&](const std::string& p) {
            return p.find(file) != std::string::npos;
          }) == 1);
  }
  CHECK(loader.list().size() == records.size());  // problems are optional
}

TEST_CASE("a loaded model outlives its loader") {
  std::shared_ptr<const pmcal::MechanismModel> model;
  {
    const pmcal::PluginLoader loader({PMCAL_TEST_PLUGIN_DIR}, false);
    model = loader.load_mechanism("i4");
  }
  REQUIRE(model);
  CHECK(model->name() == "i4");
  const pmcal::i4::I4Model direct;
  const Eigen::VectorXd xi = direct.nominal().values();
  const Eigen::Vector4d X(0.75, 0, -0.6, 0);
  CHECK(model->ikm(xi, X).isApprox(direct.ikm(xi, X), 1e-15));
  CHECK(model->jacobian(xi, X).isApprox(direct.jacobian(xi, X), 1e-15));
  CHECK(model->dkm(xi, model->ikm(xi, X)).isApprox(X, 1e-12));
}

TEST_CASE("PMCAL_PLUGIN_PATH is searched") {
  const char* old = std::getenv("PMCAL_PLUGIN_PATH");
  const std::string saved = old ? old : "";
  ::setenv("PMCAL_PLUGIN_PATH", "/nonexistent/pmcal:" PMCAL_TEST_BROKEN_PLUGIN_DIR, 1);
  const pmcal::PluginLoader loader({}, true);
  old ? ::setenv("PMCAL_PLUGIN_PATH", saved.c_str(), 1) : ::unsetenv("PMCAL_PLUGIN_PATH");

  const auto& path = loader.search_path();
  CHECK(std::find(path.begin(), path.end(), std::filesystem::path(PMCAL_TEST_BROKEN_PLUGIN_DIR)) !=
        path.end());
  const auto names = names_of(loader.list());
  CHECK(std::count(names.begin(), names.end(), "ok") == 1);
  CHECK(loader.load_mechanism("ok"));
}
