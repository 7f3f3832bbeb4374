find_package(nlohmann_json 3.10 REQUIRED)
quadsmc_add_test(cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json COST 70)
target_compile_definitions(cli_test PRIVATE QUADSMC_BIN="$<TARGET_FILE:quadsmc>")
add_dependencies(cli_test quadsmc)
quadsmc_add_test(paper_tables_test SOURCES paper_tables_test.cc LIBS quadsmc::commands)
quadsmc_add_test(calibrate_command_test SOURCES calibrate_command_test.cc LIBS quadsmc::commands quadsmc_synthetic_logs)
quadsmc_add_test(calibrate_options_file_test SOURCES calibrate_options_file_test.cc LIBS quadsmc::commands)
# README "Your own vehicle": excitation + survey flights -> calibrate -> tune -> export, at reduced size.
add_test(NAME walkthrough_own_vehicle
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/walkthrough_test.sh $<TARGET_FILE:quadsmc>
                 ${PROJECT_SOURCE_DIR}/examples/own_vehicle ${CMAKE_CURRENT_SOURCE_DIR}/data/walkthrough_tune.yaml
                 ${CMAKE_CURRENT_BINARY_DIR}/walkthrough_out)
set_tests_properties(walkthrough_own_vehicle PROPERTIES TIMEOUT 300 COST 55)
quadsmc_add_test(malformed_input_test SOURCES malformed_input_test.cc COST 30)
target_compile_definitions(malformed_input_test PRIVATE QUADSMC_BIN="$<TARGET_FILE:quadsmc>")
add_dependencies(malformed_input_test quadsmc)
# Counts heap bytes with a replaced operator new (tests/common/heap_peak.h): an executable of its own.
quadsmc_add_test(excitation_stream_test SOURCES excitation_stream_test.cc LIBS quadsmc::calibration ALONE)
