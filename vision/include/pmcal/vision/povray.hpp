// An independent renderer for pmcal's scenes: the same Scene written as a POV-Ray 3.7
// scene (a ray tracer: area light and soft shadows, metallic rods with highlights and
// reflections, a textured floor with clutter, optional focal blur) and rendered by the
// `povray` program, with the ground truth of render() (docs/rendering.md, "POV-Ray").
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "pmcal/vision/renderer.hpp"

namespace pmcal {

struct PovrayOptions {
  /// Adaptive anti-aliasing (POV-Ray's method 2): a pixel whose colour differs from a
  /// neighbour's by more than the threshold (of 1) gets up to (2^depth + 1)^2 rays; depth 1:
  /// none.
  int antialias_depth = 2;
  double antialias_threshold = 0.03;
  double light_size = 0.5;  ///< diameter of the round area light, m (soft shadows)
  int light_samples = 4;    ///< of the area light, per side (adaptive)
  double aperture = 0.0;    ///< focal blur: lens aperture, m; 0 = pinhole, all sharp
  int blur_samples = 32;    ///< rays per pixel of the focal blur
  bool clutter = true;      ///< boxes on the floor (else a bare textured floor)
  /// The rods: polished metal (highlights, reflections), matte paint, or flat (self-lit,
  /// one grey level: their edges are exactly the limbs, for tests of the geometry).
  enum class RodFinish { kMetal, kMatte, kFlat };
  RodFinish rod_finish = RodFinish::kMetal;
  /// The image's grey levels: sRGB-encoded as a camera's (POV-Ray's default), or linear
  /// in the light (an anti-aliased edge's levels then average the two sides exactly).
  bool linear_output = false;
  int threads = 1;         ///< povray's render threads (+WT)
  std::string executable;  ///< the povray program; empty: $PMCAL_POVRAY, else `povray` on PATH
};

/// The POV-Ray source of a scene whose truth is `truth` (render()'s: X_CT and the rods'
/// A_C, B_C, radius): the camera frame C becomes POV-Ray's left-handed frame by y -> -y.
/// The board's printed face is an image_map of `texture_file` (relative to the .pov),
/// written by write_povray_scene(). `seed` draws the room (floor, clutter, light).
/// InputError if the camera has lens distortion or skew (a POV-Ray camera has neither).
std::string povray_source(const Scene& scene, const Rendering& truth, const PovrayOptions& options,
                          const std::string& texture_file, double texture_ppm, std::uint64_t seed);

/// The Scene's truth, as render() computes it (same code: the rods, X_CT, corner_pixels,
/// visible fractions; the room's clutter lies behind everything and hides nothing).
Rendering povray_truth(const Scene& scene, const RenderOptions& options);

/// Writes `pov_file` and its board texture beside it (<stem>_board.png); returns the truth.
Rendering write_povray_scene(const Scene& scene, const RenderOptions& render_options,
                             const PovrayOptions& options, const std::filesystem::path& pov_file);

/// Runs povray on `pov_file` (in its folder) at the camera's size and returns the image as
/// 8-bit grey. InputError naming `what`, when povray is missing, exits non-zero (its exit
/// status and first error line) or writes no image.
cv::Mat run_povray(const std::filesystem::path& pov_file, int width, int height,
                   const PovrayOptions& options, const std::string& what);

/// render() through POV-Ray: the scene written into `work_dir` as <name>.pov, rendered,
/// then render_options' blur and noise (as render(), from its seed) and 8 bits.
Rendering render_povray(const Scene& scene, const RenderOptions& render_options,
                        const PovrayOptions& options, const std::filesystem::path& work_dir,
                        const std::string& name);

/// The povray program that run_povray() would use, or empty if none is found.
std::filesystem::path find_povray(const PovrayOptions& options = {});

}  // namespace pmcal
