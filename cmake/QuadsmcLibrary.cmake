# quadsmc_package_library(TARGET EXPORT_NAME): makes an existing library target part of the installed
# CMake package. Call it right after add_library(); the module's CMakeLists keeps its own source list.
#   - quadsmc::<EXPORT_NAME> is the alias in this tree and the imported name in an installed prefix;
#   - C++20 is a usage requirement (consumers compile with at least C++20);
#   - headers resolve as "quadsmc/<module>/<file>.h" from the source tree and from <prefix>/include;
#   - position-independent code, so that the Python module (a shared object) can link the static libraries;
#   - the target joins the quadsmcTargets export set that quadsmcConfig.cmake loads.
# Internal build flags (warnings, -Werror, sanitizers) are linked as $<BUILD_INTERFACE:quadsmc_build_flags>
# by the caller so that they never reach a consumer.
function(quadsmc_package_library target export_name)
  add_library(quadsmc::${export_name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name} POSITION_INDEPENDENT_CODE ON)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS ${target} EXPORT quadsmcTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# quadsmc_unity_build(TARGET): with QUADSMC_UNITY_BUILD (the default), the target's sources compile as a
# few large units of up to eight files each (CMake's unity build) instead of one unit per file: each
# file's headers (Eigen, Ceres, yaml-cpp, GoogleTest) are parsed and their templates instantiated once
# per unit instead of once per file, which is most of a full build's time. Not used for quadsmc::core
# and quadsmc::batch: the engine's instruction counts (docs/BENCHMARKS.md) are taken on its files built
# one by one, and a unity unit would let the compiler inline across them.
function(quadsmc_unity_build target)
  if(QUADSMC_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  endif()
endfunction()
