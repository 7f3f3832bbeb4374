add_library(quadsmc_tuning
  parameter_space.cc
  scenario_set.cc
  calibrated_sensors.cc
  cost.cc
  constraints.cc
  evaluator.cc
  search.cc
  history.cc
  tuning_config.cc
  tuner.cc
  report.cc
)
quadsmc_package_library(quadsmc_tuning tuning)
quadsmc_unity_build(quadsmc_tuning)
target_link_libraries(quadsmc_tuning PUBLIC quadsmc::io TBB::tbb PRIVATE quadsmc::batch NLopt::nlopt $<BUILD_INTERFACE:quadsmc_build_flags>)
target_compile_definitions(quadsmc_tuning PRIVATE QUADSMC_VERSION="${PROJECT_VERSION}")
