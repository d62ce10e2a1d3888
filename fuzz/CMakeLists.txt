# libFuzzer targets, one per parser (docs/reliability.md). Built only with PMCAL_FUZZ=ON
# (clang): the libraries they link carry -fsanitize=fuzzer-no-link,address,undefined
# (cmake/pmcalSanitize.cmake); each target adds libFuzzer's main. Seeds: fuzz/corpus/<target>.
#
#   pmcal_add_fuzzer(<name> [SOURCES ...] [LIBS ...] [PLUGINS ...]): fuzz_<name> from
#   fuzz_<name>.cpp. SOURCES: the parser's own files, compiled in rather than linking their
#   whole library (a smaller build); PLUGINS are built with it, for parsers that load them.
function(pmcal_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;PLUGINS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp ${ARG_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE pmcal::core ${ARG_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  if(ARG_PLUGINS)
    add_dependencies(fuzz_${name} ${ARG_PLUGINS})
  endif()
  list(APPEND PMCAL_FUZZERS fuzz_${name})
  set(PMCAL_FUZZERS ${PMCAL_FUZZERS} PARENT_SCOPE)
endfunction()

set(PMCAL_FUZZERS)
pmcal_add_fuzzer(csv)
pmcal_add_fuzzer(geometry LIBS pmcal::kernel_i4)
set(id ${PROJECT_SOURCE_DIR}/identification)
set(vision ${PROJECT_SOURCE_DIR}/vision)
set(vision_deps yaml-cpp ${OpenCV_LIBS})
pmcal_add_fuzzer(dataset SOURCES ${id}/src/dataset.cpp LIBS pmcal::kernel_i4 yaml-cpp)
target_include_directories(fuzz_dataset PRIVATE ${id}/include)
pmcal_add_fuzzer(board_spec SOURCES ${vision}/src/board_spec.cpp LIBS ${vision_deps})
pmcal_add_fuzzer(camera SOURCES ${vision}/src/camera.cpp LIBS ${vision_deps})
pmcal_add_fuzzer(urdf LIBS pmcal::urdf pmcal::kernel_i4)
pmcal_add_fuzzer(plugin_info LIBS pmcal::loader ${CMAKE_DL_LIBS} PLUGINS pmcal_mechanism_fuzz)
pmcal_add_plugin(mechanism fuzz SOURCES fuzz_plugin_helper.cpp NO_INSTALL
  OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/plugins")
target_compile_definitions(fuzz_plugin_info PRIVATE
  PMCAL_FUZZ_PLUGIN="${CMAKE_CURRENT_BINARY_DIR}/plugins/pmcal_mechanism_fuzz.so")
pmcal_add_fuzzer(scene LIBS pmcal::vision pmcal::loader
  PLUGINS pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4)
foreach(t board_spec camera)
  target_include_directories(fuzz_${t} PRIVATE ${vision}/include)
  target_include_directories(fuzz_${t} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endforeach()
pmcal_add_fuzzer(experiment LIBS pmcal::experiment pmcal::loader
  PLUGINS pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4 pmcal_identifier_jacobian
          pmcal_identifier_ikm pmcal_identifier_legs pmcal_method_legs4)
add_custom_target(pmcal_fuzzers DEPENDS ${PMCAL_FUZZERS})
