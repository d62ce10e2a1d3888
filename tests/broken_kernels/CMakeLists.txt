# Deliberately wrong mechanism kernels (broken_kernels.hpp) as plugins, for the test
# that `pmcal check` fails on them. Built into this folder, never installed.
add_custom_target(broken_kernels)
foreach(name wrong_jacobian wrong_legs)
  add_library(pmcal_broken_kernel_${name} MODULE ${name}.cpp)
  target_link_libraries(pmcal_broken_kernel_${name} PRIVATE pmcal::core pmcal::kernel_i4)
  set_target_properties(pmcal_broken_kernel_${name} PROPERTIES
    PREFIX "" OUTPUT_NAME pmcal_mechanism_${name}
    LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  add_dependencies(broken_kernels pmcal_broken_kernel_${name})
endforeach()
