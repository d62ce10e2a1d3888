# Per-pose cost of each mechanism's kinematics, with and without exact derivatives.
add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE
  benchmark::benchmark pmcal::core pmcal::kernel_i4 pmcal::kernel_gough pmcal::kernel_h4)

add_executable(bench_identification bench_identification.cpp)
target_include_directories(bench_identification PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(bench_identification PRIVATE benchmark::benchmark pmcal::identification
                      pmcal::kernel_i4 pmcal::kernel_gough)

# Observers on rendered frames: per-frame cost (Google Benchmark) and, run by hand,
# their accuracy over noise and blur.
foreach(target bench_vision bench_vision_accuracy)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE pmcal::vision pmcal::kernel_i4)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${target} PRIVATE PMCAL_BENCH_PLUGIN_DIR="${PMCAL_PLUGIN_OUTPUT_DIR}")
  add_dependencies(${target} pmcal_observer_board pmcal_observer_legs)
  add_dependencies(${target} pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4)
endforeach()
target_link_libraries(bench_vision PRIVATE benchmark::benchmark)
target_link_libraries(bench_vision_accuracy PRIVATE pmcal::kernel_gough pmcal::kernel_h4)

# Camera calibration on rendered board views, run by hand: intrinsics errors against
# their reported standard deviations.
add_executable(bench_camera_accuracy bench_camera_accuracy.cpp)
target_link_libraries(bench_camera_accuracy PRIVATE pmcal::vision)
target_include_directories(bench_camera_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/tests)
