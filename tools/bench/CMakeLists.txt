# One Google Benchmark executable, nav_bench (docs/benchmarks.md says how to run it).
find_package(benchmark REQUIRED)
file(GLOB NAV_BENCH_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc")
if(NAV_BENCH_SOURCES)
  add_executable(nav_bench ${NAV_BENCH_SOURCES})
  target_link_libraries(nav_bench PRIVATE nav_pipeline nav_solvers nav benchmark::benchmark_main nav_warnings)
endif()
if(TARGET nav_bench)
  # Benchmarks build their inputs with the tests' header-only synthetic generators.
  target_include_directories(nav_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  # The sweep benchmark runs nav sweep (tools/nav) over the embedded datasets/default drive.
  target_link_libraries(nav_bench PRIVATE nav_cli)
  target_compile_definitions(nav_bench PRIVATE NAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
