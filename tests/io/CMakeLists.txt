quadsmc_add_test(flight_log_test SOURCES flight_log_test.cc LIBS quadsmc::io)
