# Per-pose cost of each mechanism's kinematics, with and without exact derivatives.
add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE
  benchmark::benchmark pmcal::framework pmcal::kernel_i4 pmcal::kernel_gough pmcal::kernel_h4)

add_executable(bench_identification bench_identification.cpp)
target_include_directories(bench_identification PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(bench_identification PRIVATE benchmark::benchmark pmcal::identification
                      pmcal::kernel_i4)
