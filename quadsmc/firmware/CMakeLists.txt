# Firmware export: the portable C controller and the exporter.

# The C controller, compiled into the host build for software-in-the-loop.
# It is the very file that `quadsmc export` copies into the output folder.
# Installed as quadsmc::control_c (#include "quadsmc/firmware/c/quadsmc_control.h").
add_library(quadsmc_control_c STATIC c/quadsmc_control.c)
quadsmc_package_library(quadsmc_control_c control_c)
set_target_properties(quadsmc_control_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(quadsmc_control_c PRIVATE -Wdouble-promotion -Wconversion -Wshadow)
target_link_libraries(quadsmc_control_c PRIVATE $<BUILD_INTERFACE:quadsmc_build_flags>)
# libm by name (not an absolute path found here), so that the exported target works on any machine.
find_library(QUADSMC_LIBM m)
if(QUADSMC_LIBM)
  target_link_libraries(quadsmc_control_c PUBLIC m)
endif()

# The exporter carries the C sources it copies into the output folder.
set(QUADSMC_FW_GEN ${PROJECT_BINARY_DIR}/generated/quadsmc/firmware)
foreach(f quadsmc_control_h quadsmc_control_c)
  string(REPLACE "quadsmc_control_" "quadsmc_control." src ${f})
  add_custom_command(
    OUTPUT ${QUADSMC_FW_GEN}/${f}.inc
    COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/c/${src} -DOUT=${QUADSMC_FW_GEN}/${f}.inc
            -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_source.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/c/${src} ${CMAKE_CURRENT_SOURCE_DIR}/embed_source.cmake
    COMMENT "Embedding quadsmc/firmware/c/${src}")
endforeach()

add_library(quadsmc_firmware
  sil_controller.cc
  trajectory_compare.cc
  checksums.cc
  provenance_check.cc
  verification.cc
  exporter.cc
  config_writer.cc
  config_sections.cc
  ${QUADSMC_FW_GEN}/quadsmc_control_h.inc
  ${QUADSMC_FW_GEN}/quadsmc_control_c.inc
)
quadsmc_package_library(quadsmc_firmware firmware)
quadsmc_unity_build(quadsmc_firmware)
target_link_libraries(quadsmc_firmware PUBLIC quadsmc::io quadsmc::control_c PRIVATE $<BUILD_INTERFACE:quadsmc_build_flags>)
target_compile_definitions(quadsmc_firmware PRIVATE QUADSMC_VERSION="${PROJECT_VERSION}")
