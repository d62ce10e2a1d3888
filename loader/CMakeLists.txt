# pmcal_loader: finds and opens plugins by kind and name. The plugin ABI itself
# (pmcal/core/plugin.hpp) is part of the core, since every plugin compiles against it.
add_library(pmcal_loader SHARED src/loader.cpp)
add_library(pmcal::loader ALIAS pmcal_loader)
target_include_directories(pmcal_loader PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_loader PUBLIC pmcal::core PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(pmcal_loader PRIVATE
  PMCAL_PLUGIN_SUBDIR="${PMCAL_PLUGIN_SUBDIR}"
  PMCAL_DATA_SUBDIR="${PMCAL_DATA_SUBDIR}"
  PMCAL_INSTALL_PREFIX="${CMAKE_INSTALL_PREFIX}"
  PMCAL_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${PMCAL_PLUGIN_SUBDIR}")
set_target_properties(pmcal_loader PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME loader)
install(TARGETS pmcal_loader EXPORT pmcalTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
