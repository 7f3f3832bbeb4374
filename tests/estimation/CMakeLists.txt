foreach(t imu_model_test uwb_model_test range_kf_test multilateration_test ekf_jacobian_test)
  quadsmc_add_test(${t} SOURCES ${t}.cc LIBS quadsmc::core)
endforeach()
# Counts calls of a replaced global operator new: an executable of its own.
quadsmc_add_test(allocation_test SOURCES allocation_test.cc LIBS quadsmc::core ALONE)
quadsmc_add_test(ekf_consistency_test SOURCES ekf_consistency_test.cc LIBS quadsmc::core COST 100)
quadsmc_add_test(complementary_filter_test SOURCES complementary_filter_test.cc LIBS quadsmc::core COST 40)
# The estimators in the closed loop (reads the built-in experiment scenarios).
quadsmc_add_test(in_loop_test SOURCES in_loop_test.cc LIBS quadsmc::io COST 60)
