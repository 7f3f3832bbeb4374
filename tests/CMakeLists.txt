include(GoogleTest)

# quadsmc_add_test(NAME SOURCES... LIBS ... [COST SECONDS]): one GoogleTest executable per concept.
# COST: about how long the executable's slowest test runs under the sanitizers; ctest starts the
# costliest tests first when it has no timings of its own yet (a fresh clone, as in CI), so that a
# long test does not start last and leave the other cores idle. It orders tests, nothing more.
function(quadsmc_add_test name)
  cmake_parse_arguments(ARG "" "COST" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_COST)
    set(ARG_COST 0)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main quadsmc_build_flags)
  target_compile_definitions(${name} PRIVATE
    QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    QUADSMC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 COST ${ARG_COST})
endfunction()

foreach(module core estimation io tuning calibration firmware apps sweep)
  add_subdirectory(${module})
endforeach()
