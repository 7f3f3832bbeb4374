# `cpack -G DEB` (from the build folder): quadsmc_<version>_amd64.deb, installed under /usr.
# It holds the program, the static libraries with their headers and CMake package, and the Python module.
# Runtime libraries of the program are found by dpkg-shlibdeps; the CMake package also needs the
# dependencies' -dev packages (static libraries: a consumer links them), listed explicitly.
set(CPACK_PACKAGE_NAME quadsmc)
set(CPACK_PACKAGE_VENDOR "quadsmc")
set(CPACK_PACKAGE_CONTACT "quadsmc maintainers <quadsmc@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Quadrotor flight-controller design: SMC simulation, tuning, calibration, firmware export")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(QUADSMC_DEB_DEPENDS
    libeigen3-dev libboost-dev libyaml-cpp-dev nlohmann-json3-dev libnlopt-cxx-dev libceres-dev libtbb-dev libhwy-dev
    pkg-config)
if(QUADSMC_HAVE_MPI)
  list(APPEND QUADSMC_DEB_DEPENDS libopenmpi-dev)
endif()
if(QUADSMC_BUILD_PYTHON)
  # The extension module is built for this interpreter's minor version (its ABI tag is in the file name).
  set(major ${QUADSMC_PYTHON_VERSION_MAJOR})
  set(minor ${QUADSMC_PYTHON_VERSION_MINOR})
  math(EXPR next "${minor} + 1")
  list(APPEND QUADSMC_DEB_DEPENDS "python3 (>= ${major}.${minor})" "python3 (<< ${major}.${next})" python3-numpy)
endif()
list(JOIN QUADSMC_DEB_DEPENDS ", " CPACK_DEBIAN_PACKAGE_DEPENDS)
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "gnuplot-nox, python3-matplotlib")
set(CPACK_GENERATOR DEB)
include(CPack)
