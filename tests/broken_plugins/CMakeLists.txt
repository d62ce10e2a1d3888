# Deliberately broken mechanism plugins, one per failure stage of the loader, and
# one good plugin (`ok`). Built into this folder (PMCAL_TEST_BROKEN_PLUGIN_DIR of
# the tests), never installed.
set(broken noentry noinfo badsize badabi badapi nofactory throws nullfactory misnamed)

add_custom_target(broken_plugins)
foreach(name ${broken} ok)
  add_library(pmcal_broken_${name} MODULE ${name}.cpp)
  target_link_libraries(pmcal_broken_${name} PRIVATE pmcal::core)
  set_target_properties(pmcal_broken_${name} PROPERTIES
    PREFIX "" OUTPUT_NAME pmcal_mechanism_${name}
    LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  add_dependencies(broken_plugins pmcal_broken_${name})
endforeach()
target_link_libraries(pmcal_broken_ok PRIVATE pmcal::kernel_i4)

# Named like a plugin, but a text file.
set(notalib "${CMAKE_CURRENT_BINARY_DIR}/pmcal_mechanism_notalib.so")
add_custom_command(OUTPUT "${notalib}"
  COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/notalib.txt" "${notalib}"
  DEPENDS notalib.txt)
add_custom_target(pmcal_broken_notalib DEPENDS "${notalib}")
add_dependencies(broken_plugins pmcal_broken_notalib)
