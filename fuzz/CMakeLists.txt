# libFuzzer targets, one per input parser (docs/cli.md, "Fuzzing"). Built only with
# clang (-DQUADSMC_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++-14), together with
# QUADSMC_SANITIZERS so that ASan and UBSan watch every input.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "QUADSMC_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()

function(quadsmc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cc)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS} quadsmc_build_flags)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  list(APPEND QUADSMC_FUZZERS fuzz_${name})
  set(QUADSMC_FUZZERS ${QUADSMC_FUZZERS} PARENT_SCOPE)
endfunction()

quadsmc_add_fuzzer(scenario LIBS quadsmc::io)
quadsmc_add_fuzzer(gains LIBS quadsmc::io)
quadsmc_add_fuzzer(vehicle LIBS quadsmc::io)
quadsmc_add_fuzzer(trajectory_csv LIBS quadsmc::io)
quadsmc_add_fuzzer(flight_log LIBS quadsmc::io)
quadsmc_add_fuzzer(tuning_config LIBS quadsmc::tuning)
quadsmc_add_fuzzer(calibration LIBS quadsmc::io)
quadsmc_add_fuzzer(sweep_config LIBS quadsmc::sweep)
quadsmc_add_fuzzer(calibrate_options LIBS quadsmc::commands)

add_custom_target(fuzzers DEPENDS ${QUADSMC_FUZZERS})
