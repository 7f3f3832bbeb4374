include(GoogleTest)

# quadsmc_add_test(NAME SOURCES... LIBS ...): one GoogleTest executable per concept.
function(quadsmc_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main quadsmc_build_flags)
  target_compile_definitions(${name} PRIVATE
    QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    QUADSMC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(module core estimation io tuning calibration firmware apps sweep)
  add_subdirectory(${module})
endforeach()
