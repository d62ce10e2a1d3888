// The built-in I4 scene (its package's scene.yaml) at a pose: the fixture of the
// renderer tests.
#pragma once

#include "i4_kernel.hpp"
#include "pmcal/vision/renderer.hpp"
#include "pmcal/vision/scene_file.hpp"

namespace pmcal::testing {

inline const i4::I4Model& i4_model() {
  static const i4::I4Model model;
  return model;
}

/// The scene at pose X of the nominal I4, camera, board and board offset as built in.
inline Scene i4_scene(const Eigen::Vector4d& X) {
  const SceneFile file = default_scene("i4");
  Scene scene;
  scene.model = &i4_model();
  scene.xi = i4_model().nominal().values();
  scene.q = i4_model().ikm(scene.xi, X);
  scene.setup.X_CB = file.X_BC.inverse();
  scene.setup.X_ET = file.X_ET;
  scene.camera = file.camera;
  scene.board = file.board;
  return scene;
}

}  // namespace pmcal::testing
