# libnav: data model, readers/writers, geodesy, signal processing, the closed-form
# pipeline, the simulator and the metrics. Knows nothing of solvers.
file(GLOB_RECURSE NAV_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.cc")
file(GLOB_RECURSE NAV_HEADERS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.h")

add_library(nav ${NAV_SOURCES} ${NAV_HEADERS})
add_library(nav::nav ALIAS nav)
target_include_directories(nav PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(nav SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(nav
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE $<BUILD_INTERFACE:nav_warnings> ${GeographicLib_LIBRARIES} BZip2::BZip2 ZLIB::ZLIB PkgConfig::LZ4
          zstd::libzstd_shared SQLite::SQLite3 PkgConfig::LIBMD yaml-cpp
          PkgConfig::LIBZIP)
set_target_properties(nav PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(DIRECTORY nav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
