# SPDX-License-Identifier: Apache-2.0
# One test executable; every tests/**/*_test.cpp is a suite (the folders mirror src/).
# ctest discovers each test. tests/fuzz, tests/regressions and tests/install are not part of it.
file(GLOB_RECURSE MESHPOST_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER MESHPOST_TEST_SOURCES EXCLUDE REGEX "/tests/(fuzz|regressions|install)/")
add_executable(meshpost_tests ${MESHPOST_TEST_SOURCES})
target_include_directories(meshpost_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meshpost_tests PRIVATE meshpost_cli meshpost_lib meshpost_experiment GTest::gtest OpenMeshCore OpenMeshTools
                      draco::draco Eigen3::Eigen nlohmann_json::nlohmann_json pugixml::pugixml ZLIB::ZLIB)
target_compile_definitions(meshpost_tests PRIVATE
  MESHPOST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MESHPOST_FIXTURES_DIR="${PROJECT_SOURCE_DIR}/fixtures"
  MESHPOST_SHARED_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models"
  MESHPOST_NODE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools/checks/node"
  MESHPOST_CLI="$<TARGET_FILE:meshpost>"
  _USE_MATH_DEFINES)
meshpost_set_warnings(meshpost_tests)
# The test code itself at -O1 in Release: the library and the CLI it tests keep -O3,
# and the suite's own files compile in about half the time (CI time, issue #2).
target_compile_options(meshpost_tests PRIVATE $<$<CONFIG:Release>:-O1>)
file(GLOB_RECURSE MESHPOST_TEST_OPENMESH_TUS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*openmesh*.cpp)
meshpost_openmesh_sources(${MESHPOST_TEST_OPENMESH_TUS})
add_dependencies(meshpost_tests meshpost)
include(GoogleTest)
gtest_discover_tests(meshpost_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600)

# The installed package: `cmake --install` into a fresh prefix under this build, then
# a consumer (tests/install) configured with find_package(meshpost) and built against
# it (draco's install test). Not under sanitizers: the installed static libraries
# would need the sanitizer runtime in the consumer too.
if(MESHPOST_INSTALL AND NOT MESHPOST_SANITIZE)
  add_test(NAME Install.ConsumerBuildsAgainstThePackage
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install-test
                   -DFIXTURE=${PROJECT_SOURCE_DIR}/fixtures/wrl/tetra.wrl
                   -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/install/check.cmake)
  set_tests_properties(Install.ConsumerBuildsAgainstThePackage PROPERTIES TIMEOUT 600)
endif()
