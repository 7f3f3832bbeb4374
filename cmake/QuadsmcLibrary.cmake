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
