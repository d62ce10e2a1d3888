# The planar 3-RPR of docs/adding_a_mechanism.md: an out-of-tree pmcal mechanism
# plugin, built against an installed pmcal (this folder is not part of pmcal's build):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<pmcal prefix> && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(pmcal_rpr3 VERSION 0.1.0 LANGUAGES CXX)

find_package(pmcal REQUIRED)

# Builds pmcal_mechanism_rpr3.so, linked to pmcal::core.
pmcal_add_plugin(mechanism rpr3 SOURCES rpr3.cpp
                 OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} NO_INSTALL)
