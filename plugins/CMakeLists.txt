# The plugin loader. The plugin ABI itself (pmcal/plugin.hpp) is part of the
# framework, since every plugin compiles against it.
add_library(pmcal_plugins SHARED src/loader.cpp)
add_library(pmcal::plugins ALIAS pmcal_plugins)
target_include_directories(pmcal_plugins PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_plugins PUBLIC pmcal::framework PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(pmcal_plugins PRIVATE
  PMCAL_PLUGIN_SUBDIR="${PMCAL_PLUGIN_SUBDIR}"
  PMCAL_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${PMCAL_PLUGIN_SUBDIR}")
set_target_properties(pmcal_plugins PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME plugins)
install(TARGETS pmcal_plugins EXPORT pmcalTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY template DESTINATION ${CMAKE_INSTALL_DATADIR}/pmcal)
