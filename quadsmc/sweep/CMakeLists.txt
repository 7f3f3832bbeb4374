# Robustness sweeps (quadsmc sweep). MPI is optional: without it the sweep runs
# in one process on threads, and the build says so.
add_library(quadsmc_sweep
  sweep_config.cc
  sampler.cc
  statistics.cc
  sweep.cc
  mpi_runner.cc
  mpi_run_exchange.cc
)
quadsmc_package_library(quadsmc_sweep sweep)
quadsmc_unity_build(quadsmc_sweep)
# The tuner's counter-based Monte-Carlo draw (tuning::SignedUnit) is reused for the samples.
# Samples that the batched engine supports fly in its SIMD lanes (quadsmc::batch).
target_link_libraries(quadsmc_sweep PUBLIC quadsmc::core quadsmc::io quadsmc::tuning TBB::tbb
                      PRIVATE quadsmc::batch $<BUILD_INTERFACE:quadsmc_build_flags>)

option(QUADSMC_WITH_MPI "Build quadsmc sweep with MPI (OpenMPI) when it is found" ON)
# Found for C++ (a consumer of the installed package is a C++ project), without the deprecated MPI C++
# bindings: quadsmc uses the C API only.
set(MPI_CXX_SKIP_MPICXX ON)
if(QUADSMC_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(QUADSMC_WITH_MPI AND MPI_CXX_FOUND)
  message(STATUS "quadsmc sweep: MPI found (version ${MPI_CXX_VERSION}); mpirun -np K quadsmc sweep splits samples across ranks")
  target_link_libraries(quadsmc_sweep PRIVATE MPI::MPI_CXX)
  # The C API only: keeps the deprecated MPI C++ bindings out of a C++ translation unit.
  target_compile_definitions(quadsmc_sweep PRIVATE QUADSMC_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  set(QUADSMC_HAVE_MPI ON CACHE INTERNAL "")
  set(QUADSMC_MPIEXEC "${MPIEXEC_EXECUTABLE}" CACHE INTERNAL "")
else()
  message(STATUS "quadsmc sweep: MPI not found (or QUADSMC_WITH_MPI=OFF): sweeps run in one process on threads only")
  set(QUADSMC_HAVE_MPI OFF CACHE INTERNAL "")
endif()
