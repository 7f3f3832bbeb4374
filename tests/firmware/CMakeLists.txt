quadsmc_add_test(sil_controller_test SOURCES sil_controller_test.cc LIBS quadsmc::firmware)
quadsmc_add_test(exporter_test SOURCES exporter_test.cc LIBS quadsmc::firmware COST 30)
quadsmc_add_test(config_writer_test SOURCES config_writer_test.cc LIBS quadsmc::firmware)
quadsmc_add_test(export_held_out_test SOURCES export_held_out_test.cc LIBS quadsmc::firmware quadsmc::tuning)

# The exported headers and C controller compile as firmware would (host strict
# C99, Arm Cortex-M4 cross compiler when installed); prints the code size.
add_test(NAME firmware_c_compiles
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compile_c_test.sh $<TARGET_FILE:quadsmc> ${CMAKE_C_COMPILER})
set_tests_properties(firmware_c_compiles PROPERTIES TIMEOUT 300 COST 30)
