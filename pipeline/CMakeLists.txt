# nav::pipeline: the chains of problems the commands run (nav optimise's chain, the closed-form
# against optimised comparison and its held-out evaluation). Depends on solvers and libnav; knows
# nothing of the command line or of output files.
file(GLOB_RECURSE PIPELINE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.cc")
file(GLOB_RECURSE PIPELINE_HEADERS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.h")

add_library(nav_pipeline ${PIPELINE_SOURCES} ${PIPELINE_HEADERS})
add_library(nav::pipeline ALIAS nav_pipeline)
set_target_properties(nav_pipeline PROPERTIES EXPORT_NAME pipeline POSITION_INDEPENDENT_CODE ON)
target_include_directories(nav_pipeline PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(nav_pipeline PUBLIC nav_solvers nav PRIVATE $<BUILD_INTERFACE:nav_warnings>)

install(DIRECTORY nav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
