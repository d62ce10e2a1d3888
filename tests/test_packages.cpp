// Mechanism packages: each mechanism's data files (scene.yaml, experiment.yaml,
// report.yaml) found beside its plugin in the build tree, what they give against the
// geometry they describe, and a missing or broken package file refused by name.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>

#include "cli_helpers.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/experiment/experiment.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/vision/scene_file.hpp"
#include "pmcal_catch.hpp"

namespace fs = std::filesystem;
using namespace pmcal;
using Catch::Matchers::Contains;

namespace {

const fs::path kSource = PMCAL_TEST_SOURCE_DIR;

/// A prefix laid out like an install, holding a copy of the build's h4 plugin.
fs::path prefix_with_h4(const std::string& what) {
  const fs::path prefix = testing::scratch_dir(what);
  const fs::path plugins = prefix / PMCAL_TEST_PLUGIN_SUBDIR;
  fs::create_directories(plugins);
  fs::copy_file(fs::path(PMCAL_TEST_PLUGIN_DIR) / "pmcal_mechanism_h4.so",
                plugins / "pmcal_mechanism_h4.so", fs::copy_options::overwrite_existing);
  return prefix;
}

}  // namespace

TEST_CASE("mechanism packages: found beside the plugin, a copy of mechanisms/<name>/") {
  const PluginLoader loader;
  for (const std::string name : {"i4", "h4", "gough"}) {
    INFO(name);
    const auto dir = mechanism_data_dir(loader, name);
    REQUIRE(dir.has_value());
    // The build tree's share/pmcal mirrors the install's.
    CHECK(fs::equivalent(*dir, fs::path(PMCAL_TEST_DATA_OUTPUT_DIR) / "mechanisms" / name));
    for (const auto& entry : fs::directory_iterator(kSource / "mechanisms" / name)) {
      if (entry.path().extension() != ".yaml") continue;
      INFO(entry.path().string());
      const auto found = mechanism_data_file(loader, name, entry.path().filename().string());
      REQUIRE(found.has_value());
      CHECK(read_text_file(*found) == read_text_file(entry.path()));
    }
  }
  CHECK_FALSE(mechanism_data_file(loader, "h4", "experiment.yaml").has_value());
  CHECK_FALSE(mechanism_data_dir(loader, "no_such_robot").has_value());
}

TEST_CASE("built-in scenes: each package's scene.yaml places the camera and board as described") {
  struct Expected {
    std::string name;
    Eigen::Vector3d position, target, up;
    std::string board;
    double mast;  // height of the board centre above E
  };
  const std::vector<Expected> expected = {
      {"i4", {1.05, 0.0, 1.9}, {0.75, 0.0, -0.4}, {0.0, 1.0, 0.0}, "chessboard:7x4:0.04", 0.3},
      {"h4", {0.25, 0.0, 1.6}, {0.0, 0.0, -0.3}, {0.0, 1.0, 0.0}, "chessboard:7x4:0.04", 0.1},
      {"gough", {0.2, 0.1, 1.8}, {0.0, 0.0, 0.4}, {1.0, 0.0, 0.0}, "chessboard:7x4:0.025", 0.02}};
  for (const Expected& e : expected) {
    INFO(e.name);
    const SceneFile s = default_scene(e.name);
    CHECK(s.mechanism == e.name);
    CHECK(s.board.text() == e.board);
    // The camera at `position`, its optical axis z_C toward `target`, image rows down
    // against `up`: checked by geometry, not by look_at_pose.
    CHECK((s.X_BC.translation() - e.position).norm() == 0.0);
    CHECK((s.X_BC.linear().col(2) - (e.target - e.position).normalized()).norm() < 1e-15);
    CHECK(s.X_BC.linear().col(1).dot(e.up) < 0);
    CHECK(std::abs(s.X_BC.linear().col(1).dot((e.target - e.position).normalized())) < 1e-15);
    CHECK((s.X_BC.linear().transpose() * s.X_BC.linear() - Eigen::Matrix3d::Identity()).norm() <
          1e-15);
    // The board printed face up (z_T = -z_E), its centre on the mast above E.
    CHECK((s.X_ET.linear().col(2) + Eigen::Vector3d::UnitZ()).norm() < 1e-15);
    const Eigen::Vector2d c_T = s.board.top_left_T() + s.board.size() / 2;
    const Eigen::Vector3d centre_E = s.X_ET * Eigen::Vector3d(c_T.x(), c_T.y(), 0.0);
    CHECK((centre_E - Eigen::Vector3d(0, 0, e.mast)).norm() < 1e-15);
    CHECK(s.render.supersampling == 4);
    CHECK(s.render.blur_sigma_px == 0.5);
    CHECK(s.render.noise_sd == 1.0);
    CHECK(s.render.seed == 1);
    CHECK(s.joints.empty());
  }
}

TEST_CASE("compared combinations: the I4's are the paper's Table I; without report.yaml, identifiable") {
  const std::vector<std::string> names = {"L", "H", "D", "S", "q02", "q03", "q04"};
  const std::vector<Combination> i4 = compared_combinations(default_experiment(PluginLoader()), nullptr);
  REQUIRE(i4.size() == 4);
  // L, H - D, S - q02/2, S - q04/2 + q03/2 (Renaud et al. 2004, Table I).
  Eigen::MatrixXd expected(4, 7);
  expected << 1, 0, 0, 0, 0, 0, 0,  //
      0, 1, -1, 0, 0, 0, 0,         //
      0, 0, 0, 1, -0.5, 0, 0,       //
      0, 0, 0, 1, 0, 0.5, -0.5;
  for (int k = 0; k < 4; ++k) CHECK((i4[k].vector(names) - expected.row(k).transpose()).norm() == 0.0);

  IdentifiabilityReport report;
  report.identifiable = {Combination{{{"d", 1.0}, {"s", 2.0}}}};
  ExperimentConfig h4_config;  // the H4 package ships no report.yaml
  const std::vector<Combination> h4 = compared_combinations(h4_config, &report);
  REQUIRE(h4.size() == 1);
  CHECK(h4[0].text() == report.identifiable[0].text());
  CHECK(compared_combinations(h4_config, nullptr).empty());
}

TEST_CASE("default experiment: share/pmcal/experiments/default.yaml, the I4 package's experiment") {
  CHECK(default_experiment_text() ==
        read_text_file(fs::path(PMCAL_TEST_DATA_OUTPUT_DIR) / "experiments" / "default.yaml"));
  CHECK(default_experiment_text() == read_text_file(kSource / "mechanisms/i4/experiment.yaml"));
  const YAML::Node doc = YAML::Load(default_experiment_text());
  const ExperimentConfig c = default_experiment(PluginLoader());
  CHECK(c.session.model->name() == doc["mechanism"].as<std::string>());
  CHECK(c.proposed == doc["proposed"].as<std::string>());
  CHECK(c.trials == doc["trials"].as<int>());
  CHECK(c.methods.size() == doc["methods"].size());
  CHECK(c.file.empty());  // results.json records no file for the default experiment
}

TEST_CASE("mechanism packages: a missing or broken package file is refused by name") {
  const fs::path prefix = prefix_with_h4("packages_missing");
  const PluginLoader loader({prefix / PMCAL_TEST_PLUGIN_SUBDIR}, false);
  const fs::path package = prefix / PMCAL_TEST_DATA_SUBDIR / "mechanisms" / "h4";

  // No package folder beside the plugin: every place looked in is named.
  REQUIRE_THROWS_AS(default_scene("h4", loader), InputError);
  CHECK_THROWS_WITH(default_scene("h4", loader), Contains((package / "scene.yaml").string()));

  // A package without scene.yaml: that file is named, and a scene file must then be complete.
  fs::create_directories(package);
  testing::write_file(package, "report.yaml", "published: {table_ii: \"(h4 figures)\"}\n");
  CHECK(mechanism_data_dir(loader, "h4") == package);
  CHECK_THROWS_WITH(default_scene("h4", loader),
                    Contains(fmt::format("ships no scene.yaml (looked for {})",
                                         (package / "scene.yaml").string())));
  CHECK_THROWS_WITH(parse_scene(YAML::Load("mechanism: h4\n"), "only.yaml", {}, loader),
                    Contains(fmt::format("only.yaml: missing field 'camera_pose' (mechanism 'h4' "
                                         "has no built-in scene: mechanism 'h4' ships no "
                                         "scene.yaml (looked for {}))",
                                         (package / "scene.yaml").string())));

  // A broken scene.yaml is an error naming it, not taken for "no built-in scene".
  testing::write_file(package, "scene.yaml",
                      "mechanism: h4\ncamera_pose: {position: [0, 0, 2], look_at: [0, 0, 0], "
                      "up: [0, 1, 0]}\nboard: chessboard:7x4\n");
  CHECK_THROWS_WITH(parse_scene(YAML::Load("mechanism: h4\n"), "only.yaml", {}, loader),
                    Contains((package / "scene.yaml").string() + ":3: field 'board'"));
  // One naming another mechanism is refused too.
  testing::write_file(package, "scene.yaml",
                      "mechanism: i4\ncamera_pose: {position: [0, 0, 2], look_at: [0, 0, 0], "
                      "up: [0, 1, 0]}\nboard: chessboard:7x4:0.04\n");
  CHECK_THROWS_WITH(default_scene("h4", loader), Contains("names mechanism 'i4'"));
  // A complete one is used, and a scene file's fields go over it.
  testing::write_file(package, "scene.yaml",
                      "mechanism: h4\ncamera_pose: {position: [0, 0, 2], look_at: [0, 0, 0], "
                      "up: [0, 1, 0]}\nboard: chessboard:7x4:0.04\n");
  const SceneFile s =
      parse_scene(YAML::Load("mechanism: h4\nboard: chessboard:5x4:0.03\n"), "over.yaml", {}, loader);
  CHECK((s.X_BC.translation() - Eigen::Vector3d(0, 0, 2)).norm() == 0.0);
  CHECK(s.board.text() == "chessboard:5x4:0.03");
  fs::remove_all(prefix);
}

TEST_CASE("report.yaml: read from the package the experiment's loader finds, its terms checked") {
  const fs::path prefix = prefix_with_h4("packages_report");
  const fs::path plugins = prefix / PMCAL_TEST_PLUGIN_SUBDIR;
  fs::copy_file(fs::path(PMCAL_TEST_PLUGIN_DIR) / "pmcal_identifier_ikm.so",
                plugins / "pmcal_identifier_ikm.so", fs::copy_options::overwrite_existing);
  const PluginLoader loader({plugins}, false);
  const fs::path package = prefix / PMCAL_TEST_DATA_SUBDIR / "mechanisms" / "h4";
  fs::create_directories(package);
  fs::copy_file(kSource / "mechanisms/h4/scene.yaml", package / "scene.yaml");
  const fs::path config = testing::write_file(prefix, "h4.yaml",
                                              "mechanism: h4\nmethods: [ikm]\nproposed: ikm\n");

  // The default path's H4 package ships no report.yaml; this one does.
  testing::write_file(package, "report.yaml",
                      "compared_combinations: [{d: 1, s: -0.5}]\n"
                      "published: {table_ii: \"(figures of a paper)\"}\n");
  const ExperimentConfig c = read_experiment_config(loader, config);
  const std::vector<Combination> named = compared_combinations(c, nullptr);
  REQUIRE(named.size() == 1);
  CHECK(named[0].vector({"d", "s"}) == Eigen::Vector2d(1.0, -0.5));
  CHECK(c.published.at("table_ii") == "(figures of a paper)");

  // A term that is no parameter of the H4 is an error naming the file, line and name.
  testing::write_file(package, "report.yaml", "compared_combinations:\n  - {d: 1, D: -1}\n");
  CHECK_THROWS_WITH(read_experiment_config(loader, config),
                    Contains((package / "report.yaml").string() + ":2") &&
                        Contains("'D' is not a parameter of the mechanism"));
  fs::remove_all(prefix);
}
