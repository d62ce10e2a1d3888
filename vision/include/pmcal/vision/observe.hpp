// Running the observers over the images of a dataset: `pmcal observe`.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pmcal/vision/board.hpp"
#include "pmcal/vision/camera.hpp"
#include "pmcal/loader/loader.hpp"
#include "pmcal/core/mechanism.hpp"
#include "pmcal/core/observations.hpp"

namespace pmcal {

struct ObserveOptions {
  std::vector<std::string> observers = {"board", "legs"};
  std::optional<std::filesystem::path> overlay_dir;  ///< annotated copies of the images
  double time_budget_s = 0.5;                        ///< per image and observer
  int threads = 0;                                   ///< 0: all cores
  /// observe_diagnostics.csv: per image, observer and object looked for, whether it was
  /// measured, from what evidence, why not, and a chi-square per dof.
  std::optional<std::filesystem::path> diagnostics_file;
};

struct ObserveSummary {
  int images = 0;
  int boards = 0;                    ///< images with a board pose
  int rods = 0;                      ///< rod lines measured, over all images
  std::vector<std::string> missing;  ///< "image 12: board not found", "image 3, rod 5: out of view", ...
};

/// Reads each sample's image (image_dir / sample.image), runs the board observer on
/// all of them (on a dozen spread over the set first, then on the rest with the camera
/// located from those, so that it looks for each board where the model predicts it),
/// locates the camera from all the board poses with the nominal geometry (initial_setup),
/// then runs the other observers, filling the samples' board and rods. A missing or
/// unreadable image is an InputError naming it.
ObserveSummary observe_images(const PluginLoader& loader, const MechanismModel& model,
                              const Eigen::VectorXd& nominal, const CameraModel& camera,
                              const BoardSpec& board, const std::filesystem::path& image_dir,
                              std::vector<Sample>& samples, const ObserveOptions& options = {});

}  // namespace pmcal
