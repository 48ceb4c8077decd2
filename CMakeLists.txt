cmake_minimum_required(VERSION 3.18)
project(nav VERSION 0.1.0 LANGUAGES CXX)

# nav: factor-graph smoothing for car navigation with a low-cost IMU and 1 Hz GPS.
# Architecture (dependencies point one way): tools -> pipeline -> solvers -> libnav.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(NAV_BUILD_BENCHMARKS "Build the Google Benchmark executable" ON)
option(NAV_WERROR "Treat warnings in the project's own code as errors" ON)
set(NAV_SANITIZE "" CACHE STRING "Sanitizers for the project's code, e.g. address,undefined")
option(NAV_FUZZ "Build the libFuzzer targets (tools/fuzz/, clang only; docs/fuzzing.md)" OFF)

# The Python module (python/, docs/python.md) needs an interpreter with numpy and pandas: Debian's
# /usr/bin/python3 unless Python3_EXECUTABLE says otherwise (a python3 first on PATH, e.g. pyenv's,
# may have neither). pybind11 then builds for that interpreter.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the module")
endif()
find_package(Python3 3.11 COMPONENTS Interpreter Development.Module)
if(Python3_Development.Module_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NAV_SANITIZE)
  # The interpreter is not instrumented: a module with the sanitizer runtime cannot be imported.
  set(NAV_PYTHON_DEFAULT OFF)
  message(STATUS "nav: Python module not built by default with NAV_SANITIZE (the interpreter "
                 "cannot load a module carrying the AddressSanitizer runtime)")
elseif(Python3_Development.Module_FOUND AND pybind11_FOUND)
  set(NAV_PYTHON_DEFAULT ON)
else()
  set(NAV_PYTHON_DEFAULT OFF)
  message(STATUS "nav: Python module not built: it needs pybind11-dev and python3-dev "
                 "(bash tools/install_deps.sh), found Python3 development: "
                 "${Python3_Development.Module_FOUND}, pybind11: ${pybind11_FOUND}")
endif()
option(NAV_BUILD_PYTHON "Build the Python module (python/, docs/python.md)" ${NAV_PYTHON_DEFAULT})
if(NAV_BUILD_PYTHON AND NOT (Python3_Development.Module_FOUND AND pybind11_FOUND))
  message(FATAL_ERROR "NAV_BUILD_PYTHON is ON but pybind11 (pybind11-dev) or the Python 3.11 "
                      "headers (python3-dev) were not found")
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake"
     "/usr/share/cmake/geographiclib")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GeographicLib REQUIRED)
find_package(BZip2 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(zstd REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(LIBMD REQUIRED IMPORTED_TARGET libmd)
find_package(Ceres 2.1 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)
# libzip through pkg-config: Debian 12's libzip CMake config needs the zipcmp tools installed.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip>=1.7)

# Warnings for the project's own targets only (dependencies are SYSTEM includes).
add_library(nav_warnings INTERFACE)
target_compile_options(nav_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${NAV_WERROR}>:-Werror>)
if(NAV_SANITIZE)
  # GCC 12's -Wmaybe-uninitialized reports false positives inside libstdc++'s <regex> when
  # sanitizers instrument it (tests/run/run_test.cc); the normal build keeps the warning.
  target_compile_options(nav_warnings INTERFACE -fsanitize=${NAV_SANITIZE} -fno-omit-frame-pointer
                         -fno-sanitize-recover=all -Wno-maybe-uninitialized)
  target_link_options(nav_warnings INTERFACE -fsanitize=${NAV_SANITIZE})
endif()
if(NAV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "NAV_FUZZ needs clang (CXX=clang++): libFuzzer is part of clang")
  endif()
  # Coverage instrumentation of the project's code; the targets link libFuzzer's main.
  target_compile_options(nav_warnings INTERFACE -fsanitize=fuzzer-no-link)
endif()

add_subdirectory(libnav)
add_subdirectory(solvers)
add_subdirectory(pipeline)
add_subdirectory(tools)
if(NAV_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(NAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Exported package: find_package(nav) gives nav::nav, nav::solvers and nav::pipeline.
include(CMakePackageConfigHelpers)
install(TARGETS nav nav_solvers nav_pipeline EXPORT navTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT navTargets NAMESPACE nav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nav)
configure_package_config_file(cmake/navConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/navConfig.cmake"
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nav)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/navConfigVersion.cmake"
                                 COMPATIBILITY SameMajorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/navConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/navConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nav)
