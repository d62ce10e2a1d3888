# Each mechanism is a package in its folder: a header-only templated kernel (its model
# instantiated once in a static library for tests and benchmarks), a plugin that wraps it in KernelModel, and its data
# files (built-in scene, default experiment, report settings), which land in
# share/pmcal/mechanisms/<name> of the build tree and of the install.
foreach(mechanism i4 gough h4)
  add_library(pmcal_kernel_${mechanism} STATIC ${mechanism}/model.cpp)
  add_library(pmcal::kernel_${mechanism} ALIAS pmcal_kernel_${mechanism})
  target_include_directories(pmcal_kernel_${mechanism} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${mechanism}>)
  target_link_libraries(pmcal_kernel_${mechanism} PUBLIC pmcal::core)
  pmcal_add_plugin(mechanism ${mechanism} SOURCES ${mechanism}/plugin.cpp)
  file(GLOB data CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${mechanism}/*.yaml")
  pmcal_add_mechanism_data(${mechanism} FILES ${data} BUILD_PREFIX "${PROJECT_BINARY_DIR}")
endforeach()

# The I4's four-step legs procedure: a static library (for its tests) and the
# method plugin `legs4` that ships with the I4.
add_library(pmcal_i4_legs4 STATIC i4/legs4/legs_four_step.cpp i4/legs4/fixed_point.cpp)
add_library(pmcal::i4_legs4 ALIAS pmcal_i4_legs4)
set_target_properties(pmcal_i4_legs4 PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(pmcal_i4_legs4 PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/i4/legs4>)
target_link_libraries(pmcal_i4_legs4 PUBLIC pmcal::identification)
pmcal_add_plugin(method legs4 SOURCES i4/legs4/plugin.cpp)
target_link_libraries(pmcal_method_legs4 PRIVATE pmcal_i4_legs4)
