quadsmc_add_test(sweep_test SOURCES sweep_test.cc LIBS quadsmc::sweep quadsmc::batch quadsmc::commands)
if(QUADSMC_HAVE_MPI)
  # mpirun -np 1, -np 2 and -np 2 x 2 threads against one process with one thread: byte-identical files.
  add_test(NAME sweep_mpi_identical
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_sweep_test.sh $<TARGET_FILE:quadsmc> ${QUADSMC_MPIEXEC}
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/mixed_paths.yaml ${CMAKE_CURRENT_BINARY_DIR}/mpi_out)
  set_tests_properties(sweep_mpi_identical PROPERTIES TIMEOUT 300 COST 70)
endif()
