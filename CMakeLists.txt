cmake_minimum_required(VERSION 3.25)
project(quadsmc VERSION 0.1.0 LANGUAGES C CXX)

# The C++ standard is a usage requirement of each library (target_compile_features in
# cmake/QuadsmcLibrary.cmake); the build type is the caller's choice (scripts/ pass Release).
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/QuadsmcLibrary.cmake)

option(QUADSMC_WERROR "Treat compiler warnings as errors" ON)
option(QUADSMC_SANITIZERS "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QUADSMC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(QUADSMC_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(QUADSMC_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; use with QUADSMC_SANITIZERS)" OFF)
option(QUADSMC_BUILD_PYTHON "Build the Python module (pybind11)" ON)
option(QUADSMC_UNITY_BUILD "Compile the libraries outside the engine, and each module's quick tests, as a few large units" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(NLopt REQUIRED)
find_package(Ceres REQUIRED)
find_package(TBB REQUIRED)
# Google Highway (libhwy-dev): SIMD with run-time dispatch for the batched engine.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
find_program(GNUPLOT_EXECUTABLE gnuplot)

# Warning and sanitizer flags shared by every quadsmc target.
# Linked privately, as $<BUILD_INTERFACE:quadsmc_build_flags>, so that none of it reaches the installed package.
add_library(quadsmc_build_flags INTERFACE)
target_compile_features(quadsmc_build_flags INTERFACE cxx_std_20)
target_compile_options(quadsmc_build_flags INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor>
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Wpedantic>
  $<$<BOOL:${QUADSMC_WERROR}>:-Werror>
  # GCC 12 reports false -Wrestrict on std::string concatenation at -O2 (GCC bug 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<COMPILE_LANGUAGE:CXX>>:-Wno-restrict>)
# -O2 for the sanitizer tree: with clang-14 its tests ran in about 0.73 of their -O1 time and the tree
# built no slower (measured, docs/development.md "What each step costs").
set(QUADSMC_SANITIZER_OPT -O2 CACHE STRING "Optimisation level of the sanitizer build")
if(QUADSMC_SANITIZERS)
  # -g1 (after Debug's -g, so it wins): line tables only, enough for ASan's file:line stack traces;
  # full debug info made this heavily templated tree compile ~26 % slower (one TU: 54 s vs 39 s).
  target_compile_options(quadsmc_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=all ${QUADSMC_SANITIZER_OPT} -g1)
  target_link_options(quadsmc_build_flags INTERFACE -fsanitize=address,undefined)
  # GCC documents -Wmaybe-uninitialized as unreliable with sanitizers; optimised +
  # ASan it fires inside <regex> and <functional>. The Release build keeps it.
  target_compile_options(quadsmc_build_flags INTERFACE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
if(QUADSMC_FUZZ)
  # Coverage feedback for libFuzzer in every library; the fuzz targets add -fsanitize=fuzzer.
  target_compile_options(quadsmc_build_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()
target_include_directories(quadsmc_build_flags INTERFACE ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)

# Modules, in dependency order: apps -> {tuning, calibration, firmware} -> io -> core.
# The libraries live under quadsmc/ so that every header is included as "quadsmc/<module>/<file>.h",
# in this tree and in an installed prefix alike.
foreach(module core io tuning calibration firmware sweep)
  add_subdirectory(quadsmc/${module})
endforeach()
add_subdirectory(apps)
if(QUADSMC_FUZZ)
  add_subdirectory(fuzz)
endif()
if(QUADSMC_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(QUADSMC_BUILD_TESTS OR QUADSMC_BUILD_BENCH)
  add_subdirectory(tests/common)  # fixtures shared by the tests and the benchmarks
endif()
if(QUADSMC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
  # The installed package, used by a separate project (tests/consumer): install into the build folder,
  # configure, build and run. Under the sanitizers the consumer is built with them too (the installed
  # libraries need their runtime).
  set(consumer_flags "")
  if(QUADSMC_SANITIZERS)
    set(consumer_flags "-fsanitize=address,undefined")
  endif()
  add_test(NAME InstalledPackage.ConsumerSimulatesHelix
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DPREFIX=${PROJECT_BINARY_DIR}/consumer/prefix -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer/build
                   -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER} -DCXX=${CMAKE_CXX_COMPILER} -DFLAGS=${consumer_flags}
                   -P ${PROJECT_SOURCE_DIR}/cmake/RunConsumerTest.cmake)
  set_tests_properties(InstalledPackage.ConsumerSimulatesHelix PROPERTIES TIMEOUT 600 RESOURCE_LOCK install)
  if(QUADSMC_BUILD_PYTHON)
    # pytest on the module as built (build/python), not an installed copy.
    set(pytest_command ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
    if(QUADSMC_SANITIZERS)
      # The interpreter is not instrumented: the sanitizer runtime the module needs is preloaded into it
      # (tests/python/run_sanitized.sh).
      if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
        set(runtime_name libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so)
      else()
        set(runtime_name libasan.so)
      endif()
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${runtime_name} OUTPUT_VARIABLE asan_runtime
                      OUTPUT_STRIP_TRAILING_WHITESPACE)
      set(pytest_command sh ${PROJECT_SOURCE_DIR}/tests/python/run_sanitized.sh ${asan_runtime} ${Python_EXECUTABLE}
                         -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
    endif()
    add_test(NAME Python.pytest COMMAND ${pytest_command})
    set_tests_properties(Python.pytest PROPERTIES TIMEOUT 600
                         ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;QUADSMC_BIN=$<TARGET_FILE:quadsmc>")
  endif()
endif()
if(QUADSMC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# The installed package: headers, the exported library targets and their config/version files.
install(DIRECTORY quadsmc/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadsmc FILES_MATCHING PATTERN "*.h")
set(QUADSMC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/quadsmc)
install(EXPORT quadsmcTargets NAMESPACE quadsmc:: DESTINATION ${QUADSMC_CMAKE_DIR})
configure_package_config_file(cmake/quadsmcConfig.cmake.in ${PROJECT_BINARY_DIR}/quadsmcConfig.cmake
                              INSTALL_DESTINATION ${QUADSMC_CMAKE_DIR})
# 0.x: a minor version may break the API, so only the same major.minor is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/quadsmcConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/quadsmcConfig.cmake ${PROJECT_BINARY_DIR}/quadsmcConfigVersion.cmake
        DESTINATION ${QUADSMC_CMAKE_DIR})

include(cmake/QuadsmcPackaging.cmake)
