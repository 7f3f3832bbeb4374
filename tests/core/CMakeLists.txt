quadsmc_add_test(so3_test SOURCES so3_test.cc LIBS quadsmc::core)
