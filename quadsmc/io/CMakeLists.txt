find_package(nlohmann_json 3.10 REQUIRED)

# data/*/*.yaml compiled into the library (regenerated when a data file changes).
file(GLOB_RECURSE QUADSMC_DATA_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/*/*.yaml)
set(QUADSMC_EMBEDDED_CC ${PROJECT_BINARY_DIR}/generated/io/embedded_data.cc)
add_custom_command(
  OUTPUT ${QUADSMC_EMBEDDED_CC}
  COMMAND ${CMAKE_COMMAND} -DDATA_DIR=${PROJECT_SOURCE_DIR}/data -DOUT=${QUADSMC_EMBEDDED_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  DEPENDS ${QUADSMC_DATA_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  COMMENT "Embedding data/ files")

add_library(quadsmc_io
  yaml_reader.cc
  text_file.cc
  csv_table.cc
  scenario_io.cc
  scenario_writer.cc
  exact_number.cc
  validation_limits.cc
  gains_io.cc
  results_io.cc
  atomic_file.cc
  calibration_file.cc
  sha256.cc
  plots.cc
  flight_log.cc
  sim_flight_log.cc
  ${QUADSMC_EMBEDDED_CC}
)
quadsmc_package_library(quadsmc_io io)
quadsmc_unity_build(quadsmc_io)
target_link_libraries(quadsmc_io PUBLIC quadsmc::core yaml-cpp nlohmann_json::nlohmann_json
                      PRIVATE $<BUILD_INTERFACE:quadsmc_build_flags>)
