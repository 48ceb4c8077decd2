# nav::solvers: the Ceres problems. Depends on libnav only; knows nothing of file formats.
file(GLOB_RECURSE SOLVER_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.cc")
file(GLOB_RECURSE SOLVER_HEADERS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.h")

add_library(nav_solvers ${SOLVER_SOURCES} ${SOLVER_HEADERS})
add_library(nav::solvers ALIAS nav_solvers)
set_target_properties(nav_solvers PROPERTIES EXPORT_NAME solvers POSITION_INDEPENDENT_CODE ON)
target_include_directories(nav_solvers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(nav_solvers PUBLIC nav Ceres::ceres ${CMAKE_DL_LIBS} PRIVATE $<BUILD_INTERFACE:nav_warnings>)

install(DIRECTORY nav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
