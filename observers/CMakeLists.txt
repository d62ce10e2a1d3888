# pmcal_legs: the legs observer's stages as a library (limb geometry, visibility, edge
# search, line fit, profile fit, axis assembly, overlay), which its plugin wraps.
add_library(pmcal_legs SHARED
  legs/src/limbs.cpp
  legs/src/visibility.cpp
  legs/src/edge_search.cpp
  legs/src/line_fit.cpp
  legs/src/profile_model.cpp
  legs/src/profile_fit.cpp
  legs/src/strip.cpp
  legs/src/axis.cpp
  legs/src/overlay.cpp
  legs/src/legs_observer.cpp)
add_library(pmcal::legs ALIAS pmcal_legs)
target_include_directories(pmcal_legs PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/legs/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_legs PUBLIC pmcal::vision PRIVATE fmt::fmt)
set_target_properties(pmcal_legs PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME legs)
install(TARGETS pmcal_legs EXPORT pmcalTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY legs/include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The built-in observers, as observer plugins.
pmcal_add_plugin(observer board SOURCES plugins/board.cpp)
target_link_libraries(pmcal_observer_board PRIVATE pmcal::vision)
pmcal_add_plugin(observer legs SOURCES plugins/legs.cpp)
target_link_libraries(pmcal_observer_legs PRIVATE pmcal::legs)
