// pmcal observe DATASET: runs the observers (board, legs, ...) on the dataset's
// images and writes board_poses.csv and leg_lines.csv (docs/observers.md).
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/identification/dataset.hpp"
#include "pmcal/core/error.hpp"
#include "pmcal/core/io.hpp"
#include "pmcal/vision/observe.hpp"

namespace pmcal::cli {

namespace {

/// The file every overlay folder holds: a reused one is replaced, another folder refused.
constexpr const char* kOverlayMarker = "overlay.txt";

struct ObserveCommandOptions {
  std::filesystem::path dataset, overlay;
  std::string observers = "board,legs";
  bool json = false;
  int threads = 0;
};

std::vector<std::string> split_names(const std::string& list) {
  std::vector<std::string> names;
  std::stringstream in(list);
  for (std::string name; std::getline(in, name, ',');) {
    PMCAL_THROW_UNLESS(!name.empty(), InputError, "--observers '{}': an empty observer name", list);
    names.push_back(name);
  }
  PMCAL_THROW_UNLESS(!names.empty(), InputError, "--observers '{}': no observer given", list);
  return names;
}

}  // namespace

Action add_observe_command(CLI::App& app, const Globals& globals) {
  auto opt = std::make_shared<ObserveCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "observe",
      "Measure board poses and rod lines in a dataset's images; writes its observation files");
  cmd->add_option("dataset", opt->dataset,
                  "Dataset directory with images, board and camera (docs/dataset.md)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--overlay", opt->overlay, "Folder for annotated copies of the images (PNG)");
  cmd->add_option("--observers", opt->observers, "Observer plugins to run, comma separated");
  cmd->add_option("--threads", opt->threads, "Worker threads (0: all cores)")
      ->check(kThreads);
  cmd->add_flag("--json", opt->json, "Print the summary as JSON");
  return [&globals, opt]() {
    const PluginLoader loader = globals.loader();
    const std::string mechanism = read_dataset_mechanism(opt->dataset);
    const auto model = loader.load_mechanism(mechanism);
    Dataset data = read_dataset(opt->dataset, model->num_actuators());
    const std::string manifest = (opt->dataset / "dataset.yaml").string();
    PMCAL_THROW_UNLESS(data.image_dir.has_value(), InputError,
                       "{}: field 'images' (the folder of the images) is needed by pmcal observe",
                       manifest);
    PMCAL_THROW_UNLESS(
        data.board.has_value(), InputError,
        "{}: field 'board' (the board spec, e.g. chessboard:9x6:0.03) is needed by pmcal observe",
        manifest);
    PMCAL_THROW_UNLESS(data.camera_file.has_value(), InputError,
                       "{}: field 'camera' (the camera intrinsics file) is needed by pmcal observe",
                       manifest);
    BoardSpec board;
    try {
      board = parse_board_spec(*data.board);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: field 'board': {}", manifest, e.what()));
    }
    const CameraModel camera = read_camera(*data.camera_file);
    const ParameterSet nominal = load_geometry(*model, data.geometry_file);
    check_joint_strokes(data, nominal, data.geometry_file.string());
    check_dataset_rows(data, *model, nominal);
    // Checked and locked before the long work (docs/formats.md "Outputs"): the dataset's
    // files are staged and renamed into place, dataset.yaml last; the overlay folder is
    // staged and swapped in whole.
    OutputTransaction tx(opt->dataset / "dataset.yaml",
                         {.kind = OutputKind::kFiles, .what = "dataset"});
    std::optional<OutputTransaction> overlay_tx;
    if (!opt->overlay.empty())
      overlay_tx.emplace(opt->overlay, OutputOptions{.kind = OutputKind::kFolder,
                                                     .what = "overlay folder",
                                                     .marker = kOverlayMarker});
    ObserveOptions options;
    options.observers = split_names(opt->observers);
    if (overlay_tx) options.overlay_dir = overlay_tx->staging();
    options.threads = opt->threads;
    options.diagnostics_file = tx.staging() / "observe_diagnostics.csv";

    const ObserveSummary summary = observe_images(loader, *model, nominal.values(), camera, board,
                                                  *data.image_dir, data.samples, options);
    for (const auto& [name, content] : dataset_files(data, opt->dataset, nominal))
      tx.write(name, content);
    if (overlay_tx) {
      overlay_tx->write(kOverlayMarker,
                        fmt::format("Annotated copies of the images of dataset '{}', by pmcal "
                                    "observe (docs/observers.md)\n",
                                    opt->dataset.string()));
      overlay_tx->commit();
    }
    tx.commit();

    if (opt->json) {
      nlohmann::json out;
      out["images"] = summary.images;
      out["boards"] = summary.boards;
      out["rods"] = summary.rods;
      out["missing"] = summary.missing;
      std::cout << out.dump(2) << '\n';
    } else {
      std::cout << fmt::format(
          "{}: {} images, {} board poses, {} rod lines; wrote board_poses.csv, "
          "leg_lines.csv and observe_diagnostics.csv in {}\n",
          model->name(), summary.images, summary.boards, summary.rods, opt->dataset.string());
      if (!summary.missing.empty()) {
        std::cout << fmt::format("not measured ({}):\n", summary.missing.size());
        for (const auto& line : summary.missing) std::cout << "  " << line << '\n';
      }
    }
    return 0;
  };
}

}  // namespace pmcal::cli
