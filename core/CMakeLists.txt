# pmcal_core: parameters, the mechanism interface and its kernels' adapter, the
# plugin ABI, observations, locating the camera from board poses, I/O and errors.
# Every other library and every plugin builds on it.
add_library(pmcal_core SHARED
  src/camera_pose.cpp
  src/check_mechanism.cpp
  src/csv.cpp
  src/error.cpp
  src/interrupt.cpp
  src/input_limits.cpp
  src/io.cpp
  src/mechanism.cpp
  src/observations.cpp
  src/parameters.cpp
  src/yaml.cpp)
add_library(pmcal::core ALIAS pmcal_core)
target_include_directories(pmcal_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_core
  PUBLIC Eigen3::Eigen Ceres::ceres fmt::fmt
  PRIVATE yaml-cpp)
target_compile_features(pmcal_core PUBLIC cxx_std_20)
set_target_properties(pmcal_core PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME core)

install(TARGETS pmcal_core EXPORT pmcalTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
