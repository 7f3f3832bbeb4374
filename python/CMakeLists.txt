# The Python module `quadsmc`: a package folder (quadsmc/__init__.py + the pybind11 extension _quadsmc)
# built into ${PROJECT_BINARY_DIR}/python (importable next to the build: PYTHONPATH=build/python) and
# installed under <prefix>/lib/python3/dist-packages, where Debian's python3 finds it for prefix /usr.
# The bindings target Debian's interpreter: pass -DPython_EXECUTABLE=... to build for another one.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
# For the .deb's python3 dependency (cmake/QuadsmcPackaging.cmake, included from the top directory).
set(QUADSMC_PYTHON_VERSION_MAJOR ${Python_VERSION_MAJOR} PARENT_SCOPE)
set(QUADSMC_PYTHON_VERSION_MINOR ${Python_VERSION_MINOR} PARENT_SCOPE)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 REQUIRED CONFIG)

set(QUADSMC_PY_DIR ${PROJECT_BINARY_DIR}/python/quadsmc)
pybind11_add_module(quadsmc_python src/module.cc src/convert.cc)
set_target_properties(quadsmc_python PROPERTIES OUTPUT_NAME _quadsmc LIBRARY_OUTPUT_DIRECTORY ${QUADSMC_PY_DIR})
target_link_libraries(quadsmc_python PRIVATE quadsmc::commands quadsmc::sweep quadsmc::tuning quadsmc::calibration quadsmc::firmware quadsmc::io
                                             quadsmc_build_flags)
target_compile_definitions(quadsmc_python PRIVATE QUADSMC_VERSION="${PROJECT_VERSION}")

# The pure-Python part is copied next to the extension at build time.
add_custom_command(
  OUTPUT ${QUADSMC_PY_DIR}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/quadsmc/__init__.py ${QUADSMC_PY_DIR}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/quadsmc/__init__.py)
add_custom_target(quadsmc_python_files ALL DEPENDS ${QUADSMC_PY_DIR}/__init__.py)
add_dependencies(quadsmc_python quadsmc_python_files)

# Debian's layout is lib/python3/dist-packages (not lib/x86_64-linux-gnu/...): use plain "lib".
set(QUADSMC_PY_INSTALL_DIR lib/python3/dist-packages/quadsmc)
install(TARGETS quadsmc_python LIBRARY DESTINATION ${QUADSMC_PY_INSTALL_DIR})
install(FILES quadsmc/__init__.py DESTINATION ${QUADSMC_PY_INSTALL_DIR})
