# SPDX-License-Identifier: Apache-2.0
# ctest Install.ConsumerBuildsAgainstThePackage: `cmake --install` this build into a
# fresh prefix, check that the CLI landed in bin/ and the man page and completions
# under share/, then configure and build
# tests/install against find_package(meshpost) there and run it on a fixture.
# Inputs (-D): BUILD_DIR, SOURCE_DIR, WORK_DIR, FIXTURE, CXX_COMPILER.
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR FIXTURE CXX_COMPILER)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check.cmake needs -D${var}=...")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
if(NOT EXISTS "${prefix}/bin/meshpost")
  message(FATAL_ERROR "cmake --install did not put the CLI in ${prefix}/bin")
endif()
# The man page and the completions land where man and the shells look (GNUInstallDirs
# defaults under the prefix); the README says `man meshpost` works once installed.
foreach(doc share/man/man1/meshpost.1 share/bash-completion/completions/meshpost
            share/zsh/site-functions/_meshpost)
  if(NOT EXISTS "${prefix}/${doc}")
    message(FATAL_ERROR "cmake --install did not put ${doc} in ${prefix}")
  endif()
endforeach()
run("meshpost --version" "${prefix}/bin/meshpost" --version)
run("configure the consumer" ${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/install"
    -B "${WORK_DIR}/consumer" -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER})
run("build the consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/consumer")
run("run the consumer" "${WORK_DIR}/consumer/consumer" "${FIXTURE}" "${WORK_DIR}/out.glb")
if(NOT last_output MATCHES "faces ([0-9]+) ([0-9]+)")
  message(FATAL_ERROR "consumer printed '${last_output}'")
endif()
if(NOT CMAKE_MATCH_2 GREATER CMAKE_MATCH_1)
  message(FATAL_ERROR "consumer did not refine: ${last_output}")
endif()
if(NOT EXISTS "${WORK_DIR}/out.glb")
  message(FATAL_ERROR "consumer wrote no output")
endif()
message(STATUS "installed package works: ${last_output}")
file(REMOVE_RECURSE "${WORK_DIR}")
