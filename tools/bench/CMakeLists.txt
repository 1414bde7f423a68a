# meshpost vs OpenMesh ModifiedButterflyT, same inputs, same run.
add_executable(meshpost_bench bench_refine.cpp)
target_include_directories(meshpost_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(meshpost_bench PRIVATE meshpost_lib meshpost_experiment OpenMeshCore OpenMeshTools)
target_compile_definitions(meshpost_bench PRIVATE _USE_MATH_DEFINES
  MESHPOST_SHARED_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
meshpost_set_warnings(meshpost_bench)
meshpost_openmesh_sources(${CMAKE_CURRENT_SOURCE_DIR}/bench_refine.cpp)
