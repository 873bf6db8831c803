cmake_minimum_required(VERSION 3.16)
project(chibi VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Super-deformed (chibi) character models from ordinary meshes, header-only")

set(CHIBI_MAIN_PROJECT OFF)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(CHIBI_MAIN_PROJECT ON)
endif()

option(CHIBI_BUILD_TESTS "Build chibi's tests" ${CHIBI_MAIN_PROJECT})
option(CHIBI_BUILD_EXAMPLES "Build chibi's examples (chibify, chibi-bench)" ${CHIBI_MAIN_PROJECT})
option(CHIBI_INSTALL "Generate chibi's install target" ${CHIBI_MAIN_PROJECT})

if(CHIBI_MAIN_PROJECT AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
# the heat weights, the solver and the targets use std::thread (2 threads on large meshes)
find_package(Threads REQUIRED)

include(GNUInstallDirs)

add_library(chibi INTERFACE)
add_library(chibi::chibi ALIAS chibi)
set_target_properties(chibi PROPERTIES EXPORT_NAME chibi)
target_compile_features(chibi INTERFACE cxx_std_17)
target_include_directories(chibi INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(chibi INTERFACE Eigen3::Eigen Threads::Threads)

if(CHIBI_INSTALL)
  include(CMakePackageConfigHelpers)
  install(TARGETS chibi EXPORT chibiTargets)
  install(DIRECTORY include/chibi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(CHIBI_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/chibi)
  install(EXPORT chibiTargets NAMESPACE chibi:: DESTINATION ${CHIBI_CMAKE_DIR})
  configure_package_config_file(cmake/chibiConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/chibiConfig.cmake INSTALL_DESTINATION ${CHIBI_CMAKE_DIR})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/chibiConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/chibiConfig.cmake
    ${CMAKE_CURRENT_BINARY_DIR}/chibiConfigVersion.cmake DESTINATION ${CHIBI_CMAKE_DIR})
endif()

if(CHIBI_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(CHIBI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
