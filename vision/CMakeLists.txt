# pmcal_vision: camera model and calibration, boards, the synthetic renderer and the
# observer plugin interface (section III.A.2 of Renaud et al. 2004).
add_library(pmcal_vision SHARED
  src/camera.cpp
  src/camera_calibration.cpp
  src/image_file.cpp
  src/board_spec.cpp
  src/board_detect.cpp
  src/renderer.cpp
  src/povray.cpp
  src/renderer_realism.cpp
  src/renderer_effects.cpp
  src/scene_file.cpp
  src/observer.cpp
  src/observe.cpp)
add_library(pmcal::vision ALIAS pmcal_vision)
target_include_directories(pmcal_vision PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pmcal_vision
  PUBLIC pmcal::core pmcal::loader ${OpenCV_LIBS}
  PUBLIC yaml-cpp)
target_include_directories(pmcal_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
set_target_properties(pmcal_vision PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME vision)
install(TARGETS pmcal_vision EXPORT pmcalTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/pmcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
