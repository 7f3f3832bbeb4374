quadsmc_add_test(scenario_io_test SOURCES scenario_io_test.cc LIBS quadsmc::io)
