# Compiles and runs a small program against single_include/chibi/chibi.hpp only.
add_executable(test_single_header main.cpp)
target_include_directories(test_single_header PRIVATE ${PROJECT_SOURCE_DIR}/single_include)
target_link_libraries(test_single_header PRIVATE Eigen3::Eigen Threads::Threads)
target_compile_features(test_single_header PRIVATE cxx_std_17)
chibi_target_warnings(test_single_header)
add_test(NAME single_header COMMAND test_single_header)
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME single_header_up_to_date
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/amalgamate.py --check)
endif()
