# tools: the `nav` program (one executable, subcommands), the plotting script, benchmarks.
file(GLOB NAV_TOOL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.cc")
list(FILTER NAV_TOOL_SOURCES EXCLUDE REGEX ".*/(main|command)\\.cc$")
# Option parsing (command line and --config files) alone, so the fuzz targets need no solvers.
add_library(nav_command STATIC ${CMAKE_CURRENT_SOURCE_DIR}/nav/command.cc)
target_include_directories(nav_command PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/nav)
target_link_libraries(nav_command PUBLIC nav Boost::program_options PRIVATE nav_warnings)
add_library(nav_cli STATIC ${NAV_TOOL_SOURCES})
target_include_directories(nav_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/nav)
target_link_libraries(nav_cli PUBLIC nav_command nav_pipeline nav_solvers nav Boost::program_options
                      PRIVATE nav_warnings nlohmann_json::nlohmann_json)
target_compile_definitions(nav_cli PUBLIC NAV_VERSION_STRING="${PROJECT_VERSION}")
# Linked into the Python module (a shared object) too.
set_target_properties(nav_command nav_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(nav_main ${CMAKE_CURRENT_SOURCE_DIR}/nav/main.cc)
set_target_properties(nav_main PROPERTIES OUTPUT_NAME nav)
target_link_libraries(nav_main PRIVATE nav_cli nav_warnings)
install(TARGETS nav_main RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# nav run finds these in <prefix>/share/nav (the plotting script, the embedded default data).
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/plot/nav_plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/nav)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/datasets/default DESTINATION ${CMAKE_INSTALL_DATADIR}/nav/datasets)

# The fuzz targets' entry points, also replayed by tests/fuzz_regressions without libFuzzer.
add_library(nav_fuzz_targets STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_targets.cc)
target_include_directories(nav_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
target_link_libraries(nav_fuzz_targets PUBLIC nav_command nav PRIVATE nav_warnings)
if(NAV_FUZZ)
  add_subdirectory(fuzz)
endif()

if(NAV_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
