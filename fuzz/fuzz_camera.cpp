// read_camera (vision/camera.hpp): OpenCV FileStorage YAML of intrinsics, from a file.
#include "fuzz_support.hpp"
#include "pmcal/vision/camera.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = pmcal::fuzz::write_scratch("camera.yaml", pmcal::fuzz::as_text(data, size));
  pmcal::fuzz::expect_refusal_or_result([&] {
    const pmcal::CameraModel camera = pmcal::read_camera(file);
    (void)camera.project(Eigen::Vector3d(0.1, -0.2, 1.5));
  });
  return 0;
}
