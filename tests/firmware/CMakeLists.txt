quadsmc_add_test(sil_controller_test SOURCES sil_controller_test.cc LIBS quadsmc::firmware)
