# SPDX-License-Identifier: Apache-2.0
# The library: one algorithm or format per file; the file list is the architecture
# (docs/architecture.md).
file(GLOB_RECURSE MESHPOST_LIB_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/refine/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/quality/*.cpp)
add_library(meshpost_lib STATIC ${MESHPOST_LIB_SOURCES})
add_library(meshpost::meshpost ALIAS meshpost_lib)
set_target_properties(meshpost_lib PROPERTIES OUTPUT_NAME meshpost EXPORT_NAME meshpost
                                              POSITION_INDEPENDENT_CODE ON)
target_compile_features(meshpost_lib PUBLIC cxx_std_20)
target_include_directories(meshpost_lib
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# No OpenMesh here (the OFF and STL readers are our own); OpenMesh is the experiment
# target's, the tests' and the bench's.
target_link_libraries(meshpost_lib
  PRIVATE draco::draco ZLIB::ZLIB Eigen3::Eigen nlohmann_json::nlohmann_json
          pugixml::pugixml meshoptimizer::meshoptimizer Threads::Threads)
target_compile_definitions(meshpost_lib PRIVATE _USE_MATH_DEFINES)
meshpost_set_warnings(meshpost_lib)

# The paper experiment's tooling (render, simplify, the OpenMesh bridge), behind
# include/meshpost/experiment/: the CLI's render and roundtrip commands, tests, bench.
file(GLOB MESHPOST_EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/experiment/*.cpp)
add_library(meshpost_experiment STATIC ${MESHPOST_EXPERIMENT_SOURCES})
add_library(meshpost::experiment ALIAS meshpost_experiment)
set_target_properties(meshpost_experiment PROPERTIES EXPORT_NAME experiment
                                                     POSITION_INDEPENDENT_CODE ON)
target_compile_features(meshpost_experiment PUBLIC cxx_std_20)
target_include_directories(meshpost_experiment PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# openmesh_bridge.h includes OpenMesh: its users need OpenMeshCore's headers.
target_link_libraries(meshpost_experiment PUBLIC meshpost_lib OpenMeshCore
                                          PRIVATE OpenMeshTools ZLIB::ZLIB)
target_compile_definitions(meshpost_experiment PRIVATE _USE_MATH_DEFINES)
# render: PNG and JPEG textures, JPEG pictures (optional: without them render
# says so, see image_format_supported()).
find_package(PNG QUIET)
find_package(JPEG QUIET)
if(PNG_FOUND)
  target_link_libraries(meshpost_experiment PRIVATE PNG::PNG)
  target_compile_definitions(meshpost_experiment PRIVATE MESHPOST_HAVE_PNG=1)
else()
  target_compile_definitions(meshpost_experiment PRIVATE MESHPOST_HAVE_PNG=0)
endif()
if(JPEG_FOUND)
  target_link_libraries(meshpost_experiment PRIVATE JPEG::JPEG)
  target_compile_definitions(meshpost_experiment PRIVATE MESHPOST_HAVE_JPEG=1)
else()
  target_compile_definitions(meshpost_experiment PRIVATE MESHPOST_HAVE_JPEG=0)
endif()
meshpost_set_warnings(meshpost_experiment)

file(GLOB MESHPOST_OPENMESH_TUS CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/experiment/*openmesh*.cpp)
meshpost_openmesh_sources(${MESHPOST_OPENMESH_TUS})

# The command-line tool's core as a library (callable from tests: cli::run), and a
# thin main over it.
file(GLOB MESHPOST_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(FILTER MESHPOST_CLI_SOURCES EXCLUDE REGEX "/cli/main\\.cpp$")
add_library(meshpost_cli STATIC ${MESHPOST_CLI_SOURCES})
target_include_directories(meshpost_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meshpost_cli
  PUBLIC meshpost_lib meshpost_experiment
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
meshpost_set_warnings(meshpost_cli)
# --version names the commit the tool was built from (cmake/git_commit.cmake, run at
# every build, rewrites the header only when the commit changes) and the libraries'
# versions (OpenMesh's and Draco's from their headers: version_info.cpp includes only
# those).
set(MESHPOST_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_target(meshpost_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${MESHPOST_GENERATED_DIR}/meshpost_git_commit.h
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${MESHPOST_GENERATED_DIR}/meshpost_git_commit.h
  COMMENT "" VERBATIM)
add_dependencies(meshpost_cli meshpost_git_commit)
target_include_directories(meshpost_cli PRIVATE ${MESHPOST_GENERATED_DIR})
target_link_libraries(meshpost_cli PRIVATE OpenMeshCore draco::draco ZLIB::ZLIB)

add_executable(meshpost ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
target_link_libraries(meshpost PRIVATE meshpost_cli)
meshpost_set_warnings(meshpost)

# Install rules and the exported CMake package: find_package(meshpost) then
# meshpost::meshpost (and meshpost::experiment). tests/install builds a consumer.
if(MESHPOST_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set(MESHPOST_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/meshpost)
  install(TARGETS meshpost_lib meshpost_experiment EXPORT meshpostTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS meshpost RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/meshpost DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.h")
  install(EXPORT meshpostTargets NAMESPACE meshpost:: DESTINATION ${MESHPOST_CMAKE_DIR})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/meshpostConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/meshpostConfig.cmake
                                INSTALL_DESTINATION ${MESHPOST_CMAKE_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/meshpostConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/meshpostConfig.cmake
                ${PROJECT_BINARY_DIR}/meshpostConfigVersion.cmake
          DESTINATION ${MESHPOST_CMAKE_DIR})
  # The man page and completions: cmake/install_docs.cmake (included by the top level).
endif()
