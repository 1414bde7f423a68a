# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets (clang only): every decoder entry point, the refiner on
# arbitrary topology, and the whole pipeline. Each checks invariants after a
# successful parse, not just "no crash". Seeds: fixtures/ (tools/fuzz.sh).
set(MESHPOST_FUZZ_TARGETS vrml x3dv x3d gzip drc gltf obj ply off stl refine pipeline)
foreach(name ${MESHPOST_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_main.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE MESHPOST_FUZZ_TARGET_${name})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(fuzz_${name} PRIVATE meshpost_lib)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
