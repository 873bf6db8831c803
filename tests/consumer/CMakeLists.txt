# Proves both ways of consuming chibi: install + find_package(chibi CONFIG), and add_subdirectory.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND} -DCHIBI_SOURCE=${PROJECT_SOURCE_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/fp
          -DMODE=find_package -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/run.cmake)
add_test(NAME consumer_add_subdirectory
  COMMAND ${CMAKE_COMMAND} -DCHIBI_SOURCE=${PROJECT_SOURCE_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/as
          -DMODE=add_subdirectory -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/run.cmake)
set_tests_properties(consumer_find_package consumer_add_subdirectory PROPERTIES TIMEOUT 300)
