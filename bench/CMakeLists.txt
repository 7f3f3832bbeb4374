# One benchmark program per module.
foreach(b simulator_bench estimator_bench tuning_bench firmware_bench calibration_bench)
  add_executable(${b} ${b}.cc)
  target_link_libraries(${b} PRIVATE quadsmc::core quadsmc::io quadsmc::calibration benchmark::benchmark
                                     quadsmc_build_flags)
endforeach()
target_link_libraries(firmware_bench PRIVATE quadsmc::firmware)
target_link_libraries(tuning_bench PRIVATE quadsmc::tuning)

# One run, for callgrind instruction counts (docs/BENCHMARKS.md).
add_executable(simulate_once simulate_once.cc)
target_link_libraries(simulate_once PRIVATE quadsmc::core quadsmc::io quadsmc_build_flags)
