# The built-in observers, as observer plugins.
foreach(observer board legs)
  pmcal_add_plugin(observer ${observer} SOURCES plugins/${observer}.cpp)
  target_link_libraries(pmcal_observer_${observer} PRIVATE pmcal::vision)
endforeach()
