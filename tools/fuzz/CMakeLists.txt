# libFuzzer targets, one executable per reader: nav_fuzz_<target> (docs/fuzzing.md). Configured
# only with -DNAV_FUZZ=ON and clang. nav_fuzz_seeds writes the seed corpus with the project's
# writers; tools/fuzz/seeds/ holds the hand-written text seeds.
set(NAV_FUZZ_TARGETS ros1_bag ros1_deserialize message_definition zip csv nmea nmea_log mcap cdr
                     rosbag2_db3 rosbag2_metadata assemble_csv column_map config)
foreach(target ${NAV_FUZZ_TARGETS})
  add_executable(nav_fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}_fuzz.cc)
  target_link_libraries(nav_fuzz_${target} PRIVATE nav_fuzz_targets nav_warnings)
  target_link_options(nav_fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(nav_fuzz_all)
list(TRANSFORM NAV_FUZZ_TARGETS PREPEND nav_fuzz_ OUTPUT_VARIABLE NAV_FUZZ_EXECUTABLES)
add_dependencies(nav_fuzz_all ${NAV_FUZZ_EXECUTABLES} nav_fuzz_seeds)

add_executable(nav_fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cc)
target_include_directories(nav_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(nav_fuzz_seeds PRIVATE nav nav_warnings)
target_link_options(nav_fuzz_seeds PRIVATE -fsanitize=fuzzer-no-link)
