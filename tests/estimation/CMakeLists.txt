foreach(t imu_model_test uwb_model_test range_kf_test multilateration_test ekf_jacobian_test
          ekf_consistency_test complementary_filter_test allocation_test)
  quadsmc_add_test(${t} SOURCES ${t}.cc LIBS quadsmc::core)
endforeach()
# The estimators in the closed loop (reads the built-in experiment scenarios).
quadsmc_add_test(in_loop_test SOURCES in_loop_test.cc LIBS quadsmc::io)
