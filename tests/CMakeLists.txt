# Each folder of tests/ mirrors a module and builds one GoogleTest executable, nav_<folder>_tests;
# every TEST is registered with CTest separately, so CTest reports the real test count.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(nav_test_support STATIC common/test_support.cc common/zip_writer.cc
            common/output_check.cc)
target_include_directories(nav_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nav_test_support PUBLIC nav GTest::gtest PRIVATE nav_warnings)
# Where the shared real recordings may be (a user's clone has none: those tests skip).
target_compile_definitions(nav_test_support PRIVATE
  NAV_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  NAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  NAV_BINARY_DIR="${PROJECT_BINARY_DIR}")

file(GLOB NAV_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir ${NAV_TEST_DIRS})
  get_filename_component(module ${dir} NAME)
  file(GLOB test_sources CONFIGURE_DEPENDS "${dir}/*_test.cc")
  if(IS_DIRECTORY ${dir} AND test_sources)
    set(target nav_${module}_tests)
    add_executable(${target} ${test_sources})
    target_link_libraries(${target} PRIVATE nav_test_support nav_cli nav_pipeline nav_solvers nav GTest::gtest_main
                          GTest::gmock nav_warnings)
    gtest_discover_tests(${target} WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                         DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()

# The exported CMake package: install, then build a separate project with find_package(nav).
add_test(NAME package.find_package_nav
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/check_package.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(package.find_package_nav PROPERTIES TIMEOUT 300)

# nav sweep's Slurm backend on a real single-node cluster (needs root; skips outside CI when the
# cluster cannot start, fails in CI).
add_test(NAME sweep.slurm_cluster
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep/slurm_cluster.sh $<TARGET_FILE:nav_main>
                 ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/slurm_cluster_test)
set_tests_properties(sweep.slurm_cluster PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400)

# nav inspect --json's output is parsed back in its tests.
target_link_libraries(nav_tools_tests PRIVATE nlohmann_json::nlohmann_json)

# The fuzz regression inputs replay through the fuzz targets' entry points (tools/fuzz/).
target_link_libraries(nav_fuzz_regressions_tests PRIVATE nav_fuzz_targets)

# The checked-in .clang-format holds for every C++ file of the project.
add_test(NAME style.clang_format
         COMMAND sh -c "find libnav solvers pipeline tools tests python \\( -name '*.h' -o -name '*.cc' \\) -print0 | xargs -0 clang-format --dry-run -Werror"
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The Python module's pytest suites (tests/python/, one CTest test per file) and the examples of
# docs/python.md, with the interpreter the module was built for and the package from the build
# tree. Left out of sanitizer builds: the module would carry the AddressSanitizer runtime, which
# must be the first library of the process, and the interpreter is not instrumented.
if(NAV_BUILD_PYTHON AND NOT NAV_SANITIZE)
  set(NAV_PYTHON_TEST_ENV "PYTHONPATH=${NAV_PYTHON_DIR}" "NAV_EXECUTABLE=$<TARGET_FILE:nav_main>"
                          "NAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "PYTHONDONTWRITEBYTECODE=1")
  file(GLOB NAV_PYTHON_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py")
  foreach(test_file ${NAV_PYTHON_TESTS})
    get_filename_component(name ${test_file} NAME_WE)
    add_test(NAME python.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     --basetemp=${PROJECT_BINARY_DIR}/pytest-${name} ${test_file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${NAV_PYTHON_TEST_ENV}"
                         TIMEOUT 900)
  endforeach()
  add_test(NAME python.example_quickstart
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/docs/examples/quickstart.py)
  add_test(NAME python.example_sensitivity
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/docs/examples/sensitivity.py
                   --duration 120 --out ${PROJECT_BINARY_DIR}/sensitivity.png)
  set_tests_properties(python.example_quickstart python.example_sensitivity PROPERTIES
                       ENVIRONMENT "${NAV_PYTHON_TEST_ENV}" TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "x_c")
elseif(NAV_BUILD_PYTHON)
  message(STATUS "nav: the Python tests are left out of the sanitizer build (the interpreter "
                 "cannot load a module built with the AddressSanitizer runtime)")
endif()
