find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(pmcal_test_main STATIC test_main.cpp)
target_link_libraries(pmcal_test_main PUBLIC Catch2::Catch2)

# pmcal_add_test(<name> SOURCES ... [LIBS ...]): one Catch2 executable whose test
# cases ctest discovers one by one.
function(pmcal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE pmcal_test_main pmcal::core pmcal::loader ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    PMCAL_TEST_PLUGIN_DIR="${PMCAL_PLUGIN_OUTPUT_DIR}"
    PMCAL_TEST_BROKEN_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}/broken_plugins"
    PMCAL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PMCAL_TEST_PMCAL_EXE="$<TARGET_FILE:pmcal>")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  catch_discover_tests(${name} TEST_PREFIX "${name}: ")
endfunction()

pmcal_add_test(test_kinematics SOURCES test_kinematics.cpp
  LIBS pmcal::kernel_i4 pmcal::kernel_gough pmcal::kernel_h4)
pmcal_add_test(test_parameters SOURCES test_parameters.cpp LIBS pmcal::kernel_i4 pmcal::kernel_gough)
pmcal_add_test(test_plugins SOURCES test_plugins.cpp LIBS pmcal::kernel_i4)
pmcal_add_test(test_cli SOURCES test_cli.cpp)
pmcal_add_test(test_input_limits SOURCES test_input_limits.cpp LIBS yaml-cpp)
add_subdirectory(broken_plugins)
add_subdirectory(broken_kernels)
pmcal_add_test(test_check SOURCES test_check.cpp
  LIBS pmcal::kernel_i4 pmcal::kernel_gough pmcal::kernel_h4)
target_compile_definitions(test_check PRIVATE
  PMCAL_TEST_BROKEN_KERNEL_DIR="${CMAKE_CURRENT_BINARY_DIR}/broken_kernels")
add_dependencies(test_check pmcal broken_kernels pmcal_mechanism_i4 pmcal_mechanism_gough
  pmcal_mechanism_h4)
add_dependencies(test_plugins broken_plugins pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4
  pmcal_identifier_jacobian pmcal_identifier_ikm pmcal_identifier_legs pmcal_method_legs4)
add_dependencies(test_cli pmcal pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4
  pmcal_identifier_jacobian pmcal_identifier_ikm pmcal_identifier_legs pmcal_method_legs4)
add_dependencies(test_kinematics pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4)
pmcal_add_test(test_urdf SOURCES test_urdf.cpp
  LIBS pmcal::kernel_i4 pmcal::kernel_gough pmcal::kernel_h4 pmcal::urdf urdfdom::urdfdom_model)
add_dependencies(test_urdf pmcal pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4)
pmcal_add_test(test_jacobian_method SOURCES test_jacobian_method.cpp
  LIBS pmcal::identification pmcal::kernel_i4)
pmcal_add_test(test_dataset SOURCES test_dataset.cpp LIBS pmcal::identification pmcal::kernel_i4)
pmcal_add_test(test_inputs SOURCES test_inputs.cpp
  LIBS pmcal::identification pmcal::vision pmcal::kernel_i4)
add_dependencies(test_inputs pmcal pmcal_mechanism_i4 pmcal_identifier_jacobian)
pmcal_add_test(test_validation SOURCES test_validation.cpp LIBS pmcal::identification pmcal::kernel_i4)
pmcal_add_test(test_frame_terms SOURCES test_frame_terms.cpp
  LIBS pmcal::identification pmcal::kernel_i4)
pmcal_add_test(test_calibrate SOURCES test_calibrate.cpp
  LIBS pmcal::identification pmcal::kernel_i4 pmcal::i4_legs4)
add_dependencies(test_calibrate pmcal pmcal_mechanism_i4 pmcal_identifier_jacobian pmcal_identifier_ikm
  pmcal_identifier_legs pmcal_method_legs4)
pmcal_add_test(test_imperfect_data SOURCES test_imperfect_data.cpp
  LIBS pmcal::identification pmcal::kernel_i4)
add_dependencies(test_imperfect_data pmcal_identifier_jacobian pmcal_identifier_ikm pmcal_identifier_legs)
pmcal_add_test(test_generality SOURCES test_generality.cpp
  LIBS pmcal::identification pmcal::kernel_i4 pmcal::kernel_gough pmcal::kernel_h4)
add_dependencies(test_generality pmcal_identifier_jacobian pmcal_identifier_ikm pmcal_identifier_legs)
pmcal_add_test(test_legs_four_step SOURCES test_legs_four_step.cpp
  LIBS pmcal::identification pmcal::i4_legs4 pmcal::kernel_i4 pmcal::kernel_h4)
pmcal_add_test(test_camera SOURCES test_camera.cpp LIBS pmcal::vision pmcal::kernel_i4)
add_dependencies(test_camera pmcal)
pmcal_add_test(test_observers SOURCES test_observers.cpp LIBS pmcal::vision pmcal::identification pmcal::kernel_i4)
add_dependencies(test_observers pmcal pmcal_mechanism_i4 pmcal_observer_board pmcal_observer_legs)
pmcal_add_test(test_legs_shading SOURCES test_legs_shading.cpp LIBS pmcal::vision pmcal::kernel_i4)
add_dependencies(test_legs_shading pmcal_observer_legs)
pmcal_add_test(test_render SOURCES test_render.cpp LIBS pmcal::vision pmcal::kernel_i4 pmcal::kernel_h4
  pmcal::kernel_gough)
add_dependencies(test_render pmcal pmcal_mechanism_i4)
pmcal_add_test(test_experiment SOURCES test_experiment.cpp
  LIBS pmcal::experiment pmcal::identification pmcal::kernel_i4 nlohmann_json::nlohmann_json yaml-cpp)
add_dependencies(test_experiment pmcal pmcal_mechanism_i4 pmcal_identifier_jacobian pmcal_identifier_ikm
  pmcal_identifier_legs pmcal_method_legs4)
pmcal_add_test(test_legs_limbs SOURCES test_legs_limbs.cpp LIBS pmcal::legs)
pmcal_add_test(test_legs_visibility SOURCES test_legs_visibility.cpp LIBS pmcal::legs)
pmcal_add_test(test_legs_edges SOURCES test_legs_edges.cpp LIBS pmcal::legs)
pmcal_add_test(test_legs_profile SOURCES test_legs_profile.cpp LIBS pmcal::legs)
pmcal_add_test(test_legs_axis SOURCES test_legs_axis.cpp LIBS pmcal::legs)
pmcal_add_test(test_legs_strip SOURCES test_legs_strip.cpp LIBS pmcal::legs)
pmcal_add_test(test_packages SOURCES test_packages.cpp
  LIBS pmcal::experiment pmcal::vision yaml-cpp)
target_compile_definitions(test_packages PRIVATE
  PMCAL_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PMCAL_TEST_DATA_OUTPUT_DIR="${PMCAL_DATA_OUTPUT_DIR}"
  PMCAL_TEST_PLUGIN_SUBDIR="${PMCAL_PLUGIN_SUBDIR}"
  PMCAL_TEST_DATA_SUBDIR="${PMCAL_DATA_SUBDIR}")
add_dependencies(test_packages pmcal pmcal_mechanism_i4 pmcal_mechanism_gough pmcal_mechanism_h4
  pmcal_identifier_jacobian pmcal_identifier_ikm pmcal_identifier_legs pmcal_method_legs4)
# scripts/check_generic_code.sh passes on the tree and fails on a planted mechanism name.
add_test(NAME check_generic_code
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/check_generic_code_test.sh" "${PROJECT_SOURCE_DIR}")
# The package data found by an installed pmcal (cmake --install to a temporary prefix).
add_test(NAME installed_packages
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/installed_packages_test.sh" "${PROJECT_BINARY_DIR}"
          "${PROJECT_SOURCE_DIR}")
pmcal_add_test(test_methods SOURCES test_methods.cpp
  LIBS pmcal::experiment pmcal::identification pmcal::kernel_i4 pmcal::kernel_gough pmcal::kernel_h4)
add_dependencies(test_methods pmcal_identifier_jacobian pmcal_identifier_ikm pmcal_identifier_legs
  pmcal_method_legs4)
# The POV-Ray renderer path: its cases SKIP when povray is not installed.
pmcal_add_test(test_povray SOURCES test_povray.cpp LIBS pmcal::vision pmcal::kernel_i4)
add_dependencies(test_povray pmcal pmcal_mechanism_i4)
pmcal_add_test(test_legs4_session SOURCES test_legs4_session.cpp
  LIBS pmcal::experiment pmcal::identification pmcal::i4_legs4 pmcal::legs pmcal::kernel_i4)
add_dependencies(test_legs4_session pmcal_mechanism_i4 pmcal_method_legs4 pmcal_identifier_jacobian
  pmcal_identifier_ikm pmcal_identifier_legs)
pmcal_add_test(test_board_light SOURCES test_board_light.cpp LIBS pmcal::vision pmcal::kernel_i4)
add_dependencies(test_board_light pmcal_observer_board)
pmcal_add_test(test_camera_presets SOURCES test_camera_presets.cpp LIBS pmcal::vision)
pmcal_add_test(test_renderer_realism SOURCES test_renderer_realism.cpp LIBS pmcal::vision pmcal::kernel_i4
  pmcal::kernel_gough pmcal::kernel_h4)
add_dependencies(test_renderer_realism pmcal_mechanism_i4)

# The bad-input catalogue (tests/bad_inputs/README.md): one ctest per kind of input.
file(GLOB bad_input_kinds LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/*")
foreach(kind_dir IN LISTS bad_input_kinds)
  get_filename_component(kind "${kind_dir}" NAME)
  if(IS_DIRECTORY "${kind_dir}" AND NOT kind STREQUAL "common")
    add_test(NAME "bad_inputs: ${kind}"
      COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/run_cases.sh" "$<TARGET_FILE:pmcal>"
              "${kind_dir}" "${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/common")
  endif()
endforeach()
pmcal_add_test(test_outputs SOURCES test_outputs.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_outputs pmcal pmcal_mechanism_i4 pmcal_identifier_jacobian pmcal_identifier_ikm
  pmcal_identifier_legs pmcal_method_legs4 pmcal_observer_board pmcal_observer_legs)
