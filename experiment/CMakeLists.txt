# pmcal_experiment: simulated sessions (pmcal simulate) and comparative campaigns
# (pmcal experiment) with their reports.
add_library(pmcal_experiment SHARED src/session.cpp src/config.cpp src/campaign.cpp src/phases.cpp
  src/merge.cpp src/report.cpp src/package_report.cpp)
add_library(pmcal::experiment ALIAS pmcal_experiment)
target_include_directories(pmcal_experiment PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_experiment PUBLIC pmcal::vision pmcal::identification
  PRIVATE pmcal::legs yaml-cpp nlohmann_json::nlohmann_json Ceres::ceres)
target_compile_definitions(pmcal_experiment PRIVATE PMCAL_VERSION="${PROJECT_VERSION}"
  PMCAL_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}")
set_target_properties(pmcal_experiment PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME experiment)
install(TARGETS pmcal_experiment EXPORT pmcalTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The report's plotting script: installed to share/pmcal, and copied into the build
# tree's share/pmcal so that <exe>/../share/pmcal finds it there too.
set(PMCAL_REPORT_SCRIPT "${PROJECT_SOURCE_DIR}/scripts/pmcal_report.py")
configure_file(${PMCAL_REPORT_SCRIPT} "${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/pmcal/pmcal_report.py" COPYONLY)
install(PROGRAMS ${PMCAL_REPORT_SCRIPT} DESTINATION ${CMAKE_INSTALL_DATADIR}/pmcal)
