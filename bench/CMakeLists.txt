# One benchmark program per module.
foreach(b simulator_bench estimator_bench tuning_bench firmware_bench calibration_bench)
  add_executable(${b} ${b}.cc)
  target_link_libraries(${b} PRIVATE quadsmc::core quadsmc::io quadsmc::calibration benchmark::benchmark
                                     quadsmc_build_flags)
endforeach()
target_link_libraries(firmware_bench PRIVATE quadsmc::firmware)
target_link_libraries(tuning_bench PRIVATE quadsmc::tuning)
target_link_libraries(calibration_bench PRIVATE quadsmc_synthetic_logs)

# One run, for callgrind instruction counts (docs/BENCHMARKS.md).
add_executable(simulate_once simulate_once.cc)
target_link_libraries(simulate_once PRIVATE quadsmc::core quadsmc::io quadsmc_build_flags)

# The batched engine, with the minimal hand-written baseline its figures are ratios of.
add_library(minimal_baseline STATIC minimal_baseline.cc)
target_link_libraries(minimal_baseline PRIVATE quadsmc_build_flags)
add_executable(batch_bench batch_bench.cc)
target_link_libraries(batch_bench PRIVATE quadsmc::batch quadsmc::io minimal_baseline benchmark::benchmark
                                  $<$<NOT:$<BOOL:${QUADSMC_BATCH_STATIC_FLAGS}>>:PkgConfig::HWY>
                                  quadsmc_build_flags)
add_executable(batch_once batch_once.cc)
target_link_libraries(batch_once PRIVATE quadsmc::batch quadsmc::io minimal_baseline quadsmc_build_flags)

# One cost evaluation of the default tune (a controller on the training or held-out set).
add_executable(tune_once tune_once.cc)
target_link_libraries(tune_once PRIVATE quadsmc::tuning quadsmc_build_flags)

# Instructions the CPU executes inside one function, by single-stepping (for the AVX-512 builds
# valgrind cannot run; Linux x86-64 only): bench/count_instructions.sh drives it.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_executable(step_count step_count.cc)
  target_link_libraries(step_count PRIVATE quadsmc_build_flags)
endif()
