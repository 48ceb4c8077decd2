# tools: the `nav` program (one executable, subcommands), the plotting script, benchmarks.
file(GLOB NAV_TOOL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.cc")
list(FILTER NAV_TOOL_SOURCES EXCLUDE REGEX ".*/main\\.cc$")
add_library(nav_cli STATIC ${NAV_TOOL_SOURCES})
target_include_directories(nav_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/nav)
target_link_libraries(nav_cli PUBLIC nav_solvers nav Boost::program_options PRIVATE nav_warnings)
target_compile_definitions(nav_cli PUBLIC NAV_VERSION_STRING="${PROJECT_VERSION}")

add_executable(nav_main ${CMAKE_CURRENT_SOURCE_DIR}/nav/main.cc)
set_target_properties(nav_main PROPERTIES OUTPUT_NAME nav)
target_link_libraries(nav_main PRIVATE nav_cli nav_warnings)
install(TARGETS nav_main RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# nav run finds these in <prefix>/share/nav (the plotting script, the embedded default data).
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/plot/nav_plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/nav)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/datasets/default DESTINATION ${CMAKE_INSTALL_DATADIR}/nav/datasets)

if(NAV_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
