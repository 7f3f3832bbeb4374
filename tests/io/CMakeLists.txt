quadsmc_add_test(scenario_io_test SOURCES scenario_io_test.cc LIBS quadsmc::io)
quadsmc_add_test(flight_log_test SOURCES flight_log_test.cc LIBS quadsmc::io)
quadsmc_add_test(scenario_writer_test SOURCES scenario_writer_test.cc LIBS quadsmc::io)
quadsmc_add_test(atomic_file_test SOURCES atomic_file_test.cc LIBS quadsmc::io)
