# The Python module `nav` (docs/python.md): the compiled part nav._nav (pybind11, src/) over the
# commands' own code (nav_cli), and the pure-Python package (nav/) that builds DataFrames from
# its arrays. Dependencies point one way: python -> tools -> pipeline -> solvers -> libnav.
# Built into <build>/python/nav, importable with PYTHONPATH=<build>/python.
set(NAV_PYTHON_DIR "${PROJECT_BINARY_DIR}/python" CACHE INTERNAL "folder of the nav package")
pybind11_add_module(nav_python MODULE src/module.cc src/convert.cc)
set_target_properties(nav_python PROPERTIES OUTPUT_NAME _nav
                      LIBRARY_OUTPUT_DIRECTORY "${NAV_PYTHON_DIR}/nav")
target_link_libraries(nav_python PRIVATE nav_cli nav_warnings)

file(GLOB NAV_PYTHON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/nav/*.py")
set(copied)
foreach(source ${NAV_PYTHON_SOURCES})
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT "${NAV_PYTHON_DIR}/nav/${name}"
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source}
                             "${NAV_PYTHON_DIR}/nav/${name}"
                     DEPENDS ${source} COMMENT "nav package: ${name}")
  list(APPEND copied "${NAV_PYTHON_DIR}/nav/${name}")
endforeach()
add_custom_target(nav_python_package ALL DEPENDS ${copied})
add_dependencies(nav_python nav_python_package)

# cmake --install: <prefix>/lib/python3.11/dist-packages/nav (on Debian's sys.path for
# /usr/local and /usr).
set(NAV_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "where cmake --install puts the nav package, relative to the prefix")
install(TARGETS nav_python LIBRARY DESTINATION ${NAV_PYTHON_INSTALL_DIR}/nav)
install(FILES ${NAV_PYTHON_SOURCES} DESTINATION ${NAV_PYTHON_INSTALL_DIR}/nav)
