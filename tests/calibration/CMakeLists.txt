quadsmc_add_test(survey_calibration_test SOURCES survey_calibration_test.cc LIBS quadsmc::calibration quadsmc_synthetic_logs COST 45)
quadsmc_add_test(survey_solver_test SOURCES survey_solver_test.cc LIBS quadsmc::calibration)
quadsmc_add_test(truth_interpolation_test SOURCES truth_interpolation_test.cc LIBS quadsmc::calibration)
quadsmc_add_test(calibration_result_test SOURCES calibration_result_test.cc LIBS quadsmc::calibration)
quadsmc_add_test(imu_static_calibration_test SOURCES imu_static_calibration_test.cc LIBS quadsmc::calibration quadsmc_synthetic_logs)
quadsmc_add_test(flight_calibration_test SOURCES flight_calibration_test.cc LIBS quadsmc::calibration quadsmc_synthetic_logs)
# Its own binary: it replaces the global allocation functions to count the heap (tests/common/heap_peak.h).
quadsmc_add_test(flight_window_test SOURCES flight_window_test.cc LIBS quadsmc::calibration quadsmc_synthetic_logs ALONE)
# Reaches the `calibrate` command (apps/calibrate_run.h) on a simulated flight log.
quadsmc_add_test(simulated_flight_log_test SOURCES simulated_flight_log_test.cc LIBS quadsmc::commands)
quadsmc_add_test(calibrate_to_export_test SOURCES calibrate_to_export_test.cc LIBS quadsmc::commands quadsmc_synthetic_logs)
quadsmc_add_test(jacobian_covariance_test SOURCES jacobian_covariance_test.cc LIBS quadsmc::calibration)
# Reaches the `calibrate` command (apps/calibrate_run.h) too.
quadsmc_add_test(vehicle_identification_test SOURCES vehicle_identification_test.cc LIBS quadsmc::commands COST 70)
quadsmc_add_test(flight_accuracy_test SOURCES flight_accuracy_test.cc LIBS quadsmc::calibration quadsmc_synthetic_logs COST 35)
quadsmc_add_test(vehicle_identification_windows_test SOURCES vehicle_identification_windows_test.cc LIBS quadsmc::calibration)
