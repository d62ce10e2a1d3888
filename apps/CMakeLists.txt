add_executable(pmcal main.cpp eval_command.cpp plugins_command.cpp urdf_command.cpp
                     identifiability_command.cpp calibrate_command.cpp
                     camera_command.cpp render_command.cpp observe_command.cpp
                     simulate_command.cpp experiment_command.cpp check_command.cpp)
target_link_libraries(pmcal PRIVATE pmcal::core pmcal::loader pmcal::urdf pmcal::identification pmcal::vision pmcal::experiment CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_compile_definitions(pmcal PRIVATE PMCAL_VERSION="${PROJECT_VERSION}")
install(TARGETS pmcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
