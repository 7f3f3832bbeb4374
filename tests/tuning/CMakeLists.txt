quadsmc_add_test(parameter_space_test SOURCES parameter_space_test.cc LIBS quadsmc::tuning)
quadsmc_add_test(cost_test SOURCES cost_test.cc LIBS quadsmc::tuning)
quadsmc_add_test(search_test SOURCES search_test.cc LIBS quadsmc::tuning)
quadsmc_add_test(tuning_config_test SOURCES tuning_config_test.cc LIBS quadsmc::tuning)
quadsmc_add_test(tuner_test SOURCES tuner_test.cc LIBS quadsmc::tuning COST 190)
quadsmc_add_test(history_test SOURCES history_test.cc LIBS quadsmc::tuning)
quadsmc_add_test(scenario_set_test SOURCES scenario_set_test.cc LIBS quadsmc::tuning)
quadsmc_add_test(tune_command_test SOURCES tune_command_test.cc LIBS quadsmc::commands)
quadsmc_add_test(evaluator_test SOURCES evaluator_test.cc LIBS quadsmc::tuning quadsmc::batch)
quadsmc_add_test(calibrated_sensors_test SOURCES calibrated_sensors_test.cc LIBS quadsmc::tuning)
quadsmc_add_test(tune_provenance_test SOURCES tune_provenance_test.cc LIBS quadsmc::commands COST 30)
if(QUADSMC_HAVE_MPI)
  # tune under mpirun -np 1 and -np 2 against one process with one thread: the same gains.yaml.
  add_test(NAME tune_mpi_identical
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_tune_test.sh $<TARGET_FILE:quadsmc> ${QUADSMC_MPIEXEC}
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/mpi_small.yaml ${CMAKE_CURRENT_BINARY_DIR}/mpi_out)
  set_tests_properties(tune_mpi_identical PROPERTIES TIMEOUT 300 COST 160)
endif()
quadsmc_add_test(motor_lag_tuning_test SOURCES motor_lag_tuning_test.cc LIBS quadsmc::tuning quadsmc::io)
