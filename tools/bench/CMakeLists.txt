# SPDX-License-Identifier: Apache-2.0
# meshpost vs OpenMesh ModifiedButterflyT, same inputs, same run.
add_executable(meshpost_bench bench_refine.cpp bench_end_to_end.cpp)
target_include_directories(meshpost_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(meshpost_bench PRIVATE meshpost_lib meshpost_experiment OpenMeshCore OpenMeshTools)
target_compile_definitions(meshpost_bench PRIVATE _USE_MATH_DEFINES
  MESHPOST_SHARED_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models"
  MESHPOST_CLI="$<TARGET_FILE:meshpost>")
add_dependencies(meshpost_bench meshpost)  # the CLI column runs it
meshpost_set_warnings(meshpost_bench)
meshpost_openmesh_sources(${CMAKE_CURRENT_SOURCE_DIR}/bench_refine.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bench_end_to_end.cpp)
