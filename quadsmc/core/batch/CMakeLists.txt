# quadsmc::batch, the batched closed loop over Google Highway (libhwy-dev). A library of its own
# so that quadsmc::core does not load libhwy: libhwy 1.0.3 calibrates a timer with RDTSCP when it
# is loaded, an instruction valgrind 3.19 cannot run, and callgrind must keep working on Simulate().
add_library(quadsmc_batch batch_simulator.cc batch_kernel.cc)
quadsmc_package_library(quadsmc_batch batch)
target_link_libraries(quadsmc_batch PUBLIC quadsmc_core PRIVATE $<BUILD_INTERFACE:quadsmc_build_flags>)
# The kernel is compiled once per SIMD target; no contraction into fused multiply-add, so that
# every target performs the same IEEE operations lane by lane.
set_source_files_properties(batch_kernel.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

# For instruction counts under callgrind only: -DQUADSMC_BATCH_STATIC_FLAGS="-march=haswell;-maes"
# compiles the kernel for that one target (Highway's AVX2 needs AES too; no dispatch, no libhwy at
# run time). Never for a build that ships.
set(QUADSMC_BATCH_STATIC_FLAGS "" CACHE STRING "Measurement builds only: compile the batch kernel for one target")
if(QUADSMC_BATCH_STATIC_FLAGS)
  set_source_files_properties(batch_kernel.cc PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;${QUADSMC_BATCH_STATIC_FLAGS}")
  target_compile_definitions(quadsmc_batch PUBLIC QUADSMC_BATCH_STATIC=1)
  target_include_directories(quadsmc_batch PRIVATE ${HWY_INCLUDE_DIRS})
  set_property(SOURCE batch_kernel.cc APPEND PROPERTY COMPILE_DEFINITIONS HWY_COMPILE_ONLY_STATIC=1)
else()
  target_link_libraries(quadsmc_batch PRIVATE PkgConfig::HWY)
endif()

# Under the sanitizers: UndefinedBehaviorSanitizer's pointer checks (alignment, null, object-size,
# pointer-overflow, bounds, vptr) on Highway's portable target, whose vectors are arrays of lanes, made
# this one file take 280 s of CPU to compile with clang-14 -O1 (36 s without them; measured on the
# portable target alone). AddressSanitizer still checks every load and store of the kernel, and the
# arithmetic checks (signed overflow, shifts, float-to-int casts, division) stay on.
if(QUADSMC_SANITIZERS)
  set_property(SOURCE batch_kernel.cc APPEND PROPERTY COMPILE_OPTIONS
               -fno-sanitize=alignment,null,object-size,pointer-overflow,bounds,vptr)
endif()
