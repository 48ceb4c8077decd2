# A separate project that uses an installed nav through find_package (tests/package).
cmake_minimum_required(VERSION 3.18)
project(nav_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(nav REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE nav::nav nav::solvers nav::pipeline)
