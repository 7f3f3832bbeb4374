add_library(quadsmc_calibration
  calibration_result.cc
  jacobian_covariance.cc
  truth_interpolation.cc
  survey_calibration.cc
  survey_report.cc
  survey_solver.cc
  imu_static_calibration.cc
  flight_calibration.cc
  vehicle_identification.cc
  vehicle_identification_windows.cc
  vehicle_excitation_log.cc
)
quadsmc_package_library(quadsmc_calibration calibration)
quadsmc_unity_build(quadsmc_calibration)
target_link_libraries(quadsmc_calibration PUBLIC quadsmc::io quadsmc::core Ceres::ceres
                      PRIVATE $<BUILD_INTERFACE:quadsmc_build_flags>)
