# pmcal_add_plugin(<kind> <name> SOURCES ... [OUTPUT_DIRECTORY dir] [NO_INSTALL])
#
# Builds a pmcal plugin: a MODULE library named pmcal_<kind>_<name>.so that the
# loader finds by kind and name. <kind> is mechanism, observer or identifier.
function(pmcal_add_plugin kind name)
  cmake_parse_arguments(ARG "NO_INSTALL" "OUTPUT_DIRECTORY;INSTALL_DESTINATION" "SOURCES" ${ARGN})
  set(target pmcal_${kind}_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE pmcal::core)
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME ${target}
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}")
  elseif(DEFINED PMCAL_PLUGIN_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${PMCAL_PLUGIN_OUTPUT_DIR}")
  endif()
  if(NOT ARG_NO_INSTALL)
    if(ARG_INSTALL_DESTINATION)
      install(TARGETS ${target} LIBRARY DESTINATION "${ARG_INSTALL_DESTINATION}")
    elseif(DEFINED PMCAL_PLUGIN_SUBDIR)
      # lib/pmcal/plugins -> lib, where the framework library is installed.
      set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
      install(TARGETS ${target} LIBRARY DESTINATION "${PMCAL_PLUGIN_SUBDIR}")
    endif()
  endif()
endfunction()

# pmcal_add_mechanism_data(<name> FILES ... [BUILD_PREFIX dir])
#
# Ships a mechanism's package data (scene.yaml, experiment.yaml, report.yaml; see
# docs/adding_a_mechanism.md): installed to <prefix>/share/pmcal/mechanisms/<name>, where
# pmcal looks relative to the installed plugin, and copied to the same place under
# BUILD_PREFIX (default: the top build folder, which pmcal's own build lays out like an
# install) so that a plugin run from the build tree finds it too.
function(pmcal_add_mechanism_data name)
  cmake_parse_arguments(ARG "" "BUILD_PREFIX" "FILES" ${ARGN})
  if(NOT DEFINED PMCAL_DATA_SUBDIR)
    message(FATAL_ERROR "pmcal_add_mechanism_data: PMCAL_DATA_SUBDIR is not set (find_package(pmcal) first)")
  endif()
  if(NOT ARG_BUILD_PREFIX)
    set(ARG_BUILD_PREFIX "${CMAKE_BINARY_DIR}")
  endif()
  set(subdir "${PMCAL_DATA_SUBDIR}/mechanisms/${name}")
  foreach(file ${ARG_FILES})
    get_filename_component(absolute "${file}" ABSOLUTE)
    get_filename_component(base "${file}" NAME)
    configure_file("${absolute}" "${ARG_BUILD_PREFIX}/${subdir}/${base}" COPYONLY)
    install(FILES "${absolute}" DESTINATION "${subdir}")
  endforeach()
endfunction()
