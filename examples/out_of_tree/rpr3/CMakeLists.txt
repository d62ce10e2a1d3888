# The planar 3-RPR of docs/adding_a_mechanism.md: an out-of-tree pmcal mechanism
# package, built against an installed pmcal (this folder is not part of pmcal's build):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<pmcal prefix> && cmake --build build
#   cmake --install build --prefix <any prefix>
cmake_minimum_required(VERSION 3.25)
project(pmcal_rpr3 VERSION 0.1.0 LANGUAGES CXX)

find_package(pmcal REQUIRED)

# pmcal_mechanism_rpr3.so, linked to pmcal::core, installed to <prefix>/lib/pmcal/plugins.
# In the build folder it lands in the same place under build/, so that the build folder is
# laid out like an install and pmcal finds the package data beside the plugin there too.
pmcal_add_plugin(mechanism rpr3 SOURCES rpr3.cpp
                 OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/${PMCAL_PLUGIN_SUBDIR})
# Its built-in scene, default experiment and bodies (drawn by the realism presets): <prefix>/share/pmcal/mechanisms/rpr3/.
pmcal_add_mechanism_data(rpr3 FILES package/scene.yaml package/experiment.yaml package/bodies.yaml)
