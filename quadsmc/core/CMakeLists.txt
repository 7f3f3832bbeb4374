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
)
add_library(quadsmc::core ALIAS quadsmc_core)
target_link_libraries(quadsmc_core PUBLIC Eigen3::Eigen Boost::headers PRIVATE quadsmc_build_flags)
target_include_directories(quadsmc_core PUBLIC ${PROJECT_SOURCE_DIR})

# Sensor models and estimators add their sources to the same target.
add_subdirectory(estimation)
