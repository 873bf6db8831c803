# cmake -P script: installs chibi into a temporary prefix (find_package mode) and builds and runs
# the tiny consumer in tests/consumer/project against it, or against chibi's source tree.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
get_filename_component(project_dir ${CMAKE_CURRENT_LIST_DIR}/project ABSOLUTE)
if(MODE STREQUAL "find_package")
  run(${CMAKE_COMMAND} -S ${CHIBI_SOURCE} -B ${WORK}/chibi-build -DCMAKE_INSTALL_PREFIX=${WORK}/prefix
      -DCHIBI_BUILD_TESTS=OFF -DCHIBI_BUILD_EXAMPLES=OFF -DCHIBI_INSTALL=ON)
  run(${CMAKE_COMMAND} --install ${WORK}/chibi-build)
  run(${CMAKE_COMMAND} -S ${project_dir} -B ${WORK}/build -DCMAKE_PREFIX_PATH=${WORK}/prefix
      -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
else()
  run(${CMAKE_COMMAND} -S ${project_dir} -B ${WORK}/build -DCHIBI_DIR_SOURCE=${CHIBI_SOURCE}
      -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
endif()
run(${CMAKE_COMMAND} --build ${WORK}/build)
run(${WORK}/build/consumer)
message(STATUS "consumer (${MODE}) built and ran")
