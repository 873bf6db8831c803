# One test executable per area (tests/<area>/*.cpp), sharing one precompiled doctest main.
include(${PROJECT_SOURCE_DIR}/cmake/chibiWarnings.cmake)

find_package(doctest QUIET)
if(NOT TARGET doctest::doctest)
  find_path(DOCTEST_INCLUDE_DIR doctest/doctest.h REQUIRED)
  add_library(doctest::doctest INTERFACE IMPORTED)
  set_target_properties(doctest::doctest PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${DOCTEST_INCLUDE_DIR})
endif()

add_library(chibi_test_main STATIC support/main.cpp)
target_link_libraries(chibi_test_main PUBLIC doctest::doctest chibi::chibi)
target_include_directories(chibi_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The real test characters live beside the project (../shared/data/meshes); tests skip without them.
get_filename_component(CHIBI_TEST_MESHES "${PROJECT_SOURCE_DIR}/../shared/data/meshes" ABSOLUTE)
target_compile_definitions(chibi_test_main PUBLIC CHIBI_TEST_MESHES="${CHIBI_TEST_MESHES}")
chibi_target_warnings(chibi_test_main)

find_package(glm QUIET)

# Each area's test files compile as one translation unit (a unity build): every file that runs the
# pipeline instantiates the whole library, so one translation unit per area instead of one per file
# cut the fresh build+test by minutes. -DCHIBI_TEST_UNITY=OFF compiles them one by one (a faster
# rebuild after editing a single test file).
option(CHIBI_TEST_UNITY "compile each test area as one translation unit" ON)

set(CHIBI_TEST_AREAS geometry mesh io skeleton embed weights energy solver stylize samples render)
foreach(area IN LISTS CHIBI_TEST_AREAS)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(sources)
    add_executable(test_${area} ${sources})
    set_target_properties(test_${area} PROPERTIES UNITY_BUILD ${CHIBI_TEST_UNITY} UNITY_BUILD_BATCH_SIZE 0)
    target_link_libraries(test_${area} PRIVATE chibi_test_main)
    if(TARGET glm::glm)
      target_link_libraries(test_${area} PRIVATE glm::glm)
      target_compile_definitions(test_${area} PRIVATE CHIBI_HAVE_GLM=1)
    endif()
    chibi_target_warnings(test_${area})
    add_test(NAME ${area} COMMAND test_${area})
  endif()
endforeach()

# heads.json (the head ground truth of the shared characters) is read with nlohmann-json
# (test_embed: the embedded head; test_stylize: the SD output's head)
find_package(nlohmann_json 3 QUIET)
foreach(area embed stylize)
  if(TARGET test_${area} AND nlohmann_json_FOUND)
    target_link_libraries(test_${area} PRIVATE nlohmann_json::nlohmann_json)
    target_compile_definitions(test_${area} PRIVATE CHIBI_HAVE_JSON=1)
  endif()
endforeach()

if(TARGET test_render)
  find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb)
  if(STB_INCLUDE_DIR)
    target_include_directories(test_render PRIVATE ${STB_INCLUDE_DIR} ${PROJECT_SOURCE_DIR}/examples)
  endif()
endif()

add_subdirectory(single_header)
add_subdirectory(consumer)

# chibify end to end (tests/cli/test_cli.sh)
if(TARGET chibify)
  add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:chibify>
           ${CHIBI_TEST_MESHES} ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
  set_tests_properties(cli PROPERTIES TIMEOUT 300)
  # chibify --batch over a folder of good and bad files (tests/cli/test_batch.sh)
  add_test(NAME cli_batch COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_batch.sh $<TARGET_FILE:chibify>
           ${CMAKE_CURRENT_BINARY_DIR}/batch_work ${CHIBI_TEST_MESHES})
  set_tests_properties(cli_batch PROPERTIES TIMEOUT 120)
  # the glTF output against the Khronos validator, installed with npm into the build folder
  # (tests/cli/test_gltf.sh; skipped when node, npm or the registry is missing)
  add_test(NAME gltf_validator COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_gltf.sh $<TARGET_FILE:chibify>
           ${CHIBI_TEST_MESHES} ${CMAKE_CURRENT_BINARY_DIR}/gltf_work ${CMAKE_BINARY_DIR}/npm)
  set_tests_properties(gltf_validator PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# chibi-quality --turn: a quarter turn leaves the knight's measures as they are (tests/cli/test_quality_turn.py)
if(TARGET chibi-quality)
  add_test(NAME quality_turn COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_quality_turn.py
           $<TARGET_FILE:chibi-quality> ${CHIBI_TEST_MESHES})
  set_tests_properties(quality_turn PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
endif()

# the pipeline fuzzer's checked-in corpus, replayed without libFuzzer (tools/fuzz/fuzz_pipeline.cpp:
# any crash, abort or exception other than chibi::Error fails it)
add_executable(fuzz_pipeline_replay ${PROJECT_SOURCE_DIR}/tools/fuzz/fuzz_pipeline.cpp
                                    ${PROJECT_SOURCE_DIR}/tools/fuzz/replay.cpp)
target_link_libraries(fuzz_pipeline_replay PRIVATE chibi::chibi)
chibi_target_warnings(fuzz_pipeline_replay)
add_test(NAME fuzz_pipeline_corpus COMMAND fuzz_pipeline_replay ${PROJECT_SOURCE_DIR}/tools/fuzz/corpus_pipeline)
set_tests_properties(fuzz_pipeline_corpus PROPERTIES TIMEOUT 300)

# the custom adapter example runs and checks itself
if(TARGET custom_adapter)
  add_test(NAME custom_adapter COMMAND custom_adapter)
endif()

# the layout rules (tools/check_layout.py) and the formatting of the headers (.clang-format)
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME layout COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check_layout.py)
endif()
find_program(CHIBI_CLANG_FORMAT NAMES clang-format clang-format-14)
if(CHIBI_CLANG_FORMAT)
  file(GLOB_RECURSE CHIBI_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/*.hpp)
  add_test(NAME format COMMAND ${CHIBI_CLANG_FORMAT} --dry-run --Werror ${CHIBI_HEADERS})
endif()

# portability: the same program from g++/libstdc++ and from clang++/libc++ (C++17, C++20)
add_executable(test_portability portability/main.cpp)
target_link_libraries(test_portability PRIVATE chibi::chibi)
target_compile_features(test_portability PRIVATE cxx_std_17)
chibi_target_warnings(test_portability)
find_program(CHIBI_CLANGXX NAMES clang++ clang++-14)
if(CHIBI_CLANGXX)  # with libc++ (Debian: libc++-dev libc++abi-dev, which the test command installs)
  get_target_property(CHIBI_EIGEN_DIR Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  list(GET CHIBI_EIGEN_DIR 0 CHIBI_EIGEN_DIR)
  add_test(NAME portability
           COMMAND ${CMAKE_COMMAND} -DCLANGXX=${CHIBI_CLANGXX} -DSOURCE=${PROJECT_SOURCE_DIR} -DEIGEN=${CHIBI_EIGEN_DIR}
                   -DREFERENCE=$<TARGET_FILE:test_portability> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/portability/run.cmake)
  set_tests_properties(portability PROPERTIES TIMEOUT 600)
else()
  add_test(NAME portability COMMAND test_portability)
endif()
