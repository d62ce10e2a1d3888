// read_dataset (identification/dataset.hpp) of an I4 dataset folder. An input packs the
// folder's files, separated by lines "%%", in this order: dataset.yaml, geometry.yaml,
// joints.csv, board_poses.csv, leg_lines.csv; a file the input does not reach is absent.
// An accepted dataset is then checked against its geometry's strokes, as calibrate does.
#include <array>

#include "fuzz_support.hpp"
#include "i4_kernel.hpp"
#include "pmcal/identification/dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pmcal::i4::I4Model model;
  static const std::array<const char*, 5> kFiles = {"dataset.yaml", "geometry.yaml", "joints.csv",
                                                    "board_poses.csv", "leg_lines.csv"};
  const std::filesystem::path dir = pmcal::fuzz::scratch_dir() / "dataset";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto parts = pmcal::fuzz::split_parts(pmcal::fuzz::as_text(data, size), kFiles.size());
  for (std::size_t i = 0; i < parts.size(); ++i)
    pmcal::fuzz::write_scratch(std::string("dataset/") + kFiles[i], parts[i]);
  pmcal::fuzz::expect_refusal_or_result([&] {
    (void)pmcal::read_dataset_mechanism(dir);
    const pmcal::Dataset d = pmcal::read_dataset(dir, model.num_actuators());
    pmcal::ParameterSet geometry = model.nominal();
    geometry.load_yaml(d.geometry_file);
    pmcal::check_joint_strokes(d, geometry, d.geometry_file.string());
  });
  return 0;
}
