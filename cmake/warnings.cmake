# SPDX-License-Identifier: Apache-2.0
# Per-target warnings and sanitizers (never global CMAKE_CXX_FLAGS).
function(meshpost_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 reports std::string operator+ at -O2/-O3 as overlapping memcpy (GCC PR 105651,
    # a false positive fixed in GCC 13).
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(MESHPOST_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(MESHPOST_BUILD_FUZZERS)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  if(MESHPOST_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${MESHPOST_SANITIZE} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${MESHPOST_SANITIZE})
  endif()
endfunction()

# OpenMesh's headers trip -Wmaybe-uninitialized under g++ 12 (STYLE.md §3); only the
# files that include OpenMesh get this.
function(meshpost_openmesh_sources)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS
      "-Wno-maybe-uninitialized;-Wno-error=maybe-uninitialized;-Wno-shadow;-Wno-pedantic")
  else()
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-Wno-shadow;-Wno-pedantic")
  endif()
endfunction()
