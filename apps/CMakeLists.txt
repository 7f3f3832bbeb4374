# Command implementations are a library so that tests reach them; main.cc only wires.
add_library(quadsmc_commands
  simulate_command.cc
  reproduce_command.cc
  paper_tables.cc
  export_command.cc
  calibrate_command.cc
  calibrate_options_file.cc
  calibrate_run.cc
  command.cc
  tune_command.cc
  sweep_command.cc
)
add_library(quadsmc::commands ALIAS quadsmc_commands)
quadsmc_unity_build(quadsmc_commands)
# Position-independent: the Python module (a shared object) links it for `calibrate`.
set_target_properties(quadsmc_commands PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(quadsmc_commands
  PUBLIC quadsmc::io quadsmc::tuning quadsmc::calibration quadsmc::firmware quadsmc::sweep CLI11::CLI11
  PRIVATE quadsmc_build_flags)

add_executable(quadsmc main.cc)
target_link_libraries(quadsmc PRIVATE quadsmc::commands quadsmc_build_flags)
install(TARGETS quadsmc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
