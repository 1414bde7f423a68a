# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.22)
project(meshpost VERSION 0.1.0 LANGUAGES CXX)

set(is_top_level OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(is_top_level ON)
endif()

option(MESHPOST_BUILD_TESTS "Build the test suite" ${is_top_level})
option(MESHPOST_BUILD_BENCH "Build tools/bench (needs Google Benchmark)" ${is_top_level})
option(MESHPOST_BUILD_FUZZERS "Build libFuzzer targets (clang only)" OFF)
# -Werror in our own builds (the presets, CI), not when another project adds us.
option(MESHPOST_WERROR "Treat warnings as errors" ${is_top_level})
option(MESHPOST_INSTALL "Install rules and the meshpost CMake package" ${is_top_level})
set(MESHPOST_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

include(cmake/warnings.cmake)
# compile_commands.json for clang-tidy (tools/checks/clang-tidy-changed.sh).
if(is_top_level)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

find_package(draco REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(pugixml REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(src)

if(MESHPOST_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(MESHPOST_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MESHPOST_BUILD_FUZZERS needs clang (cmake --preset fuzz)")
  endif()
  add_subdirectory(tests/fuzz)
endif()

if(MESHPOST_BUILD_BENCH)
  find_package(benchmark QUIET)
  add_subdirectory(tools/bench)
endif()

# Man page and shell completions (cmake/install_docs.cmake), with the tool's own
# install rules: a parent project that turns MESHPOST_INSTALL off installs neither.
if(MESHPOST_INSTALL)
  include(cmake/install_docs.cmake)
endif()
