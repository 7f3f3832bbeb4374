add_library(quadsmc_core
  so3.cc
  vehicle.cc
  quadrotor_plant.cc
  trajectory.cc
  desired_attitude.cc
  smc_controller.cc
  pd_controller.cc
  pid_controller.cc
  disturbance.cc
  metrics.cc
  simulator.cc
  estimation_spec.cc
  estimated_simulation.cc
  batch/batch_simulator.cc
  batch/batch_kernel.cc
)
quadsmc_package_library(quadsmc_core core)
target_link_libraries(quadsmc_core PUBLIC Eigen3::Eigen Boost::headers
                      PRIVATE PkgConfig::HWY $<BUILD_INTERFACE:quadsmc_build_flags>)
# The batched engine's kernel is compiled once per SIMD target; no contraction into fused
# multiply-add, so that every target performs the same IEEE operations lane by lane.
set_source_files_properties(batch/batch_kernel.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

# Sensor models and estimators add their sources to the same target.
add_subdirectory(estimation)
