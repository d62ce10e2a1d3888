# An out-of-tree pmcal mechanism plugin, built against an installed pmcal:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<pmcal prefix> && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(pmcal_biglide VERSION 0.1.0 LANGUAGES CXX)

find_package(pmcal REQUIRED)

# Builds pmcal_mechanism_biglide.so, linked to pmcal::core.
pmcal_add_plugin(mechanism biglide SOURCES biglide.cpp
                 OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} NO_INSTALL)
