// SPDX-License-Identifier: Apache-2.0
// Reads a file, refines it (uniform, two levels) and writes a GLB, through the installed
// public headers only. Prints "faces <before> <after>".
#include <cstdio>

#include "meshpost/meshpost.h"

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: consumer IN OUT.glb\n");
        return 1;
    }
    auto in = meshpost::read_scene(argv[1]);
    if (!in) {
        std::fprintf(stderr, "%s\n", in.error().to_string().c_str());
        return 2;
    }
    const std::size_t before = in->scene.face_count();
    // Uniform: the default feature rules leave a tetrahedron (all creases) as it is.
    meshpost::RefineOptions options;
    options.uniform = true;
    auto refined = meshpost::refine(in->scene, options);
    if (!refined) {
        std::fprintf(stderr, "%s\n", refined.error().to_string().c_str());
        return 3;
    }
    auto written = meshpost::write_scene(refined->scene, argv[2]);
    if (!written) {
        std::fprintf(stderr, "%s\n", written.error().to_string().c_str());
        return 4;
    }
    std::printf("faces %zu %zu\n", before, refined->scene.face_count());
    return 0;
}
