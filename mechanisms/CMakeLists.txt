# Each mechanism: a header-only templated kernel (usable directly by tests and
# benchmarks) and a plugin that wraps it in KernelModel.
foreach(mechanism i4 gough h4)
  add_library(pmcal_kernel_${mechanism} INTERFACE)
  add_library(pmcal::kernel_${mechanism} ALIAS pmcal_kernel_${mechanism})
  target_include_directories(pmcal_kernel_${mechanism} INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${mechanism}>)
  target_link_libraries(pmcal_kernel_${mechanism} INTERFACE pmcal::core)
  pmcal_add_plugin(mechanism ${mechanism} SOURCES ${mechanism}/plugin.cpp)
endforeach()
