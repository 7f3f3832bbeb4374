# ctest step (cmake -P): install this build into PREFIX, configure and build tests/consumer against
# PREFIX only, and run its helix check. Arguments: -DBUILD_DIR= -DSOURCE_DIR= -DPREFIX= -DWORK_DIR=
# [-DLAUNCHER=] [-DCXX=] [-DFLAGS=] (compile and link flags of the consumer: the sanitizers when the
# installed libraries were built with them).
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message("${out}")
endfunction()

file(REMOVE_RECURSE ${PREFIX} ${WORK_DIR})
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX})
set(extra)
if(LAUNCHER)
  list(APPEND extra -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
if(CXX)
  list(APPEND extra -DCMAKE_CXX_COMPILER=${CXX})
endif()
if(FLAGS)
  list(APPEND extra "-DCMAKE_CXX_FLAGS=${FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${FLAGS}")
endif()
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${PREFIX} ${extra})
# The package must come from PREFIX, not from another installed copy.
file(STRINGS ${WORK_DIR}/CMakeCache.txt dir_line REGEX "^quadsmc_DIR:")
string(REGEX REPLACE "^quadsmc_DIR:[A-Z]+=" "" found_dir "${dir_line}")
file(REAL_PATH ${found_dir} found_dir)
file(REAL_PATH ${PREFIX} prefix_real)
string(FIND "${found_dir}" "${prefix_real}/" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "find_package(quadsmc) found ${found_dir}, not the package installed in ${PREFIX}")
endif()
run(${CMAKE_COMMAND} --build ${WORK_DIR})
run(${WORK_DIR}/helix_check)
