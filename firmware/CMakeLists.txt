# Firmware export (issue 6): the portable C controller and the exporter.

# The C controller, compiled into the host build for software-in-the-loop.
# It is the very file that `quadsmc export` copies into the output folder.
add_library(quadsmc_control_c STATIC c/quadsmc_control.c)
set_target_properties(quadsmc_control_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(quadsmc_control_c PRIVATE -Wdouble-promotion -Wconversion -Wshadow)
target_link_libraries(quadsmc_control_c PRIVATE quadsmc_build_flags)
find_library(QUADSMC_LIBM m)
if(QUADSMC_LIBM)
  target_link_libraries(quadsmc_control_c PUBLIC ${QUADSMC_LIBM})
endif()

add_library(quadsmc_firmware
  sil_controller.cc
  trajectory_compare.cc
)
add_library(quadsmc::firmware ALIAS quadsmc_firmware)
target_link_libraries(quadsmc_firmware PUBLIC quadsmc::io quadsmc_control_c PRIVATE quadsmc_build_flags)
target_compile_definitions(quadsmc_firmware PRIVATE
  QUADSMC_CONTROL_C_DIR="${CMAKE_CURRENT_SOURCE_DIR}/c")
