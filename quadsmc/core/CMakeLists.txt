add_library(quadsmc_core
  so3.cc
  cpu_dispatch.cc
  vehicle.cc
  actuator_dynamics.cc
  quadrotor_plant.cc
  trajectory.cc
  desired_attitude.cc
  controller_types.cc
  smc_controller.cc
  pd_controller.cc
  pid_controller.cc
  disturbance.cc
  metrics.cc
  simulator.cc
  estimated_simulation.cc
)
quadsmc_package_library(quadsmc_core core)
target_link_libraries(quadsmc_core PUBLIC Eigen3::Eigen Boost::headers PRIVATE $<BUILD_INTERFACE:quadsmc_build_flags>)

# Sensor models and estimators add their sources to the same target.
add_subdirectory(estimation)

# The engine's instruction counts (docs/BENCHMARKS.md) are taken on a Release build with one unit
# per file; the sanitizer tree takes none, so there the core compiles as unity units like the rest.
if(QUADSMC_SANITIZERS)
  quadsmc_unity_build(quadsmc_core)
endif()

# The batched engine (Highway), a library of its own: see batch/CMakeLists.txt.
add_subdirectory(batch)
