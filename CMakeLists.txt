cmake_minimum_required(VERSION 3.25)
project(pmcal VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Kinematic calibration of parallel mechanisms by vision")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PMCAL_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(PMCAL_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
# Sanitizer and fuzzing builds (docs/reliability.md), each in a build folder of its own.
option(PMCAL_SANITIZE "Build everything with -fsanitize=address,undefined" OFF)
option(PMCAL_FUZZ "Build the libFuzzer targets of fuzz/ (clang; implies PMCAL_SANITIZE)" OFF)
include(cmake/pmcalSanitize.cmake)

include(GNUInstallDirs)
# The build tree mirrors the install tree, so that `pmcal` finds its plugins
# relative to its own location in both.
set(PMCAL_PLUGIN_SUBDIR "${CMAKE_INSTALL_LIBDIR}/pmcal/plugins")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(PMCAL_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/${PMCAL_PLUGIN_SUBDIR}")
# Package data (mechanisms/<name>/*.yaml, experiments/default.yaml): <prefix>/share/pmcal,
# mirrored in the build tree's share/pmcal.
set(PMCAL_DATA_SUBDIR "${CMAKE_INSTALL_DATADIR}/pmcal")
set(PMCAL_DATA_OUTPUT_DIR "${PROJECT_BINARY_DIR}/${PMCAL_DATA_SUBDIR}")
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
# Debian 12's urdfdom config defines the imported targets urdfdom::urdfdom_model etc.
# (and urdfdom_LIBRARIES); it finds console_bridge and urdfdom_headers itself.
find_package(urdfdom REQUIRED)
find_package(OpenCV 4.5 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)

include(cmake/pmcalPlugin.cmake)
# The mechanism template for out-of-tree plugins, installed as a starting point.
install(DIRECTORY examples/out_of_tree/template DESTINATION ${CMAKE_INSTALL_DATADIR}/pmcal)

add_subdirectory(core)
add_subdirectory(loader)
add_subdirectory(urdf)
add_subdirectory(identification)
add_subdirectory(vision)
add_subdirectory(observers)
add_subdirectory(experiment)
add_subdirectory(mechanisms)
add_subdirectory(apps)

# The experiment `pmcal experiment` runs without a configuration: the paper's, of the I4.
set(PMCAL_DEFAULT_EXPERIMENT "${PROJECT_SOURCE_DIR}/mechanisms/i4/experiment.yaml" CACHE FILEPATH
    "Experiment configuration installed as share/pmcal/experiments/default.yaml")
configure_file("${PMCAL_DEFAULT_EXPERIMENT}" "${PMCAL_DATA_OUTPUT_DIR}/experiments/default.yaml"
               COPYONLY)
install(FILES "${PMCAL_DATA_OUTPUT_DIR}/experiments/default.yaml"
        DESTINATION "${PMCAL_DATA_SUBDIR}/experiments")

if(PMCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PMCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
if(PMCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# ---- install and package config ------------------------------------------------
include(CMakePackageConfigHelpers)
set(PMCAL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/pmcal")
install(EXPORT pmcalTargets NAMESPACE pmcal:: DESTINATION "${PMCAL_CMAKE_DIR}")
configure_package_config_file(cmake/pmcalConfig.cmake.in
  "${PROJECT_BINARY_DIR}/pmcalConfig.cmake" INSTALL_DESTINATION "${PMCAL_CMAKE_DIR}"
  PATH_VARS PMCAL_PLUGIN_SUBDIR)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/pmcalConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/pmcalConfig.cmake"
              "${PROJECT_BINARY_DIR}/pmcalConfigVersion.cmake"
              cmake/pmcalPlugin.cmake
        DESTINATION "${PMCAL_CMAKE_DIR}")
