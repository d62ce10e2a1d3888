add_library(pmcal_framework SHARED
  src/csv.cpp
  src/error.cpp
  src/io.cpp
  src/mechanism.cpp
  src/parameters.cpp
  src/urdf.cpp)
add_library(pmcal::framework ALIAS pmcal_framework)
target_include_directories(pmcal_framework PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_framework
  PUBLIC Eigen3::Eigen Ceres::ceres fmt::fmt
  PRIVATE yaml-cpp
          # urdfdom's parser, with the tinyxml and console_bridge it brings (used in
          # urdf.cpp only): private, so that installed consumers do not need it.
          urdfdom::urdfdom_model console_bridge::console_bridge)
target_compile_features(pmcal_framework PUBLIC cxx_std_20)
set_target_properties(pmcal_framework PROPERTIES
  OUTPUT_NAME pmcal_framework VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME framework)

install(TARGETS pmcal_framework EXPORT pmcalTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
