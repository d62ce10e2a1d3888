# pmcal_identification: datasets, validation, the Method interface and the error-term methods
# (docs/dataset.md, section III.B and IV of Renaud et al. 2004).
set(PMCAL_IDENTIFICATION_SOURCES
  
  src/dataset.cpp
  src/outliers.cpp
  src/validation.cpp
  src/identifiability.cpp
  src/identify.cpp
  src/jacobian_method.cpp
  src/simulate.cpp
  src/frame_terms.cpp
  src/calibrate.cpp
  src/error_term.cpp
  src/method.cpp)

add_library(pmcal_identification SHARED ${PMCAL_IDENTIFICATION_SOURCES})
add_library(pmcal::identification ALIAS pmcal_identification)
target_include_directories(pmcal_identification PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_identification
  PUBLIC pmcal::core pmcal::loader
  PRIVATE yaml-cpp Ceres::ceres)
set_target_properties(pmcal_identification PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME identification)

install(TARGETS pmcal_identification EXPORT pmcalTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The built-in error terms, as identifier plugins.
foreach(term jacobian ikm legs)
  pmcal_add_plugin(identifier ${term} SOURCES plugins/${term}.cpp)
  target_link_libraries(pmcal_identifier_${term} PRIVATE pmcal::identification)
endforeach()
