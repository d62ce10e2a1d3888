# pmcal_urdf: a geometry written as and read from a URDF (docs/urdf.md). The only
# library that links urdfdom, and privately, so that its users do not need it.
add_library(pmcal_urdf SHARED src/urdf.cpp)
add_library(pmcal::urdf ALIAS pmcal_urdf)
target_include_directories(pmcal_urdf PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_urdf
  PUBLIC pmcal::core
  PRIVATE urdfdom::urdfdom_model console_bridge::console_bridge)
set_target_properties(pmcal_urdf PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME urdf)

install(TARGETS pmcal_urdf EXPORT pmcalTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
