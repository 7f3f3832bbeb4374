add_library(quadsmc_io
  yaml_reader.cc
  flight_log.cc
)
add_library(quadsmc::io ALIAS quadsmc_io)
target_link_libraries(quadsmc_io PUBLIC quadsmc::core yaml-cpp PRIVATE quadsmc_build_flags)
