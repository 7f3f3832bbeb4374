include(GoogleTest)

# quadsmc_add_test(NAME SOURCES... LIBS... [COST SECONDS] [ALONE]): the GoogleTest suites of one concept.
# COST: about how long the executable's slowest test runs under the sanitizers; ctest starts the
# costliest tests first when it has no timings of its own yet (a fresh clone, as in CI), so that a
# long test does not start last and leave the other cores idle. It orders tests, nothing more.
# With QUADSMC_UNITY_BUILD, the quick suites of a folder (no COST) are not an executable each: they
# join the folder's one executable, <folder>_tests (tests/core -> core_tests), compiled as a few unity
# units, which builds in about a third of the time of one unit and one link per file. ctest still runs
# every test case on its own (gtest_discover_tests), so tests do not share a process. A suite with a
# COST, a target setting of its own, or global state (a replaced operator new) is built ALONE.
function(quadsmc_add_test name)
  cmake_parse_arguments(ARG "ALONE" "COST" "SOURCES;LIBS" ${ARGN})
  if(QUADSMC_UNITY_BUILD AND NOT ARG_COST AND NOT ARG_ALONE)
    get_property(started DIRECTORY PROPERTY QUADSMC_GROUP_SOURCES SET)
    if(NOT started)
      cmake_language(DEFER CALL quadsmc_add_test_group)
    endif()
    set_property(DIRECTORY APPEND PROPERTY QUADSMC_GROUP_SOURCES ${ARG_SOURCES})
    set_property(DIRECTORY APPEND PROPERTY QUADSMC_GROUP_LIBS ${ARG_LIBS})
    return()
  endif()
  if(NOT ARG_COST)
    set(ARG_COST 0)
  endif()
  quadsmc_test_executable(${name} "${ARG_SOURCES}" "${ARG_LIBS}" ${ARG_COST})
endfunction()

# The folder's executable of quick suites, made once the folder's CMakeLists has declared them all.
function(quadsmc_add_test_group)
  get_property(sources DIRECTORY PROPERTY QUADSMC_GROUP_SOURCES)
  get_property(libs DIRECTORY PROPERTY QUADSMC_GROUP_LIBS)
  list(REMOVE_DUPLICATES libs)
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  quadsmc_test_executable(${folder}_tests "${sources}" "${libs}" 0)
  set_target_properties(${folder}_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
endfunction()

function(quadsmc_test_executable name sources libs cost)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${libs} GTest::gtest_main quadsmc_build_flags)
  target_compile_definitions(${name} PRIVATE
    QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    QUADSMC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 COST ${cost})
endfunction()

foreach(module core estimation io tuning calibration firmware apps sweep)
  add_subdirectory(${module})
endforeach()
