// SPDX-License-Identifier: Apache-2.0
// Test shapes with exact counts, and helpers shared by the suites.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "meshpost/mesh.h"
#include "meshpost/refine.h"

namespace meshpost::test {

Mesh tetrahedron();
Mesh octahedron();
Mesh icosahedron();
/// Icosahedron subdivided `levels` times (midpoints projected to the unit sphere).
Mesh icosphere(int levels);
/// Torus of radii big_r (ring), r (tube) with m x n quads split into triangles (all valence 6).
Mesh torus(int m, int n, float big_r = 1.0f, float r = 0.35f);
/// Unit cube, 8 vertices, 12 triangles: every edge a 90° crease or a diagonal.
Mesh cube();
/// Open cylinder (no caps) with `rings` rows of `segments` quads: two rim boundaries.
Mesh open_cylinder(int segments, int rings);
/// Flat n x n grid in the z = 0 plane (boundary all around).
Mesh grid(int n);
/// A grid folded 90° along x = 0: a sharp edge between two flat halves.
Mesh folded_grid(int n);
/// A bipyramid whose two apexes have valence k (equator vertices valence 4).
Mesh bipyramid(int k);
/// A random closed mesh: an icosphere with jittered radii.
Mesh bumpy_sphere(int levels, unsigned seed);

/// (b - a) x (c - a) of face f = (a, b, c): twice its area, along its normal.
std::array<double, 3> face_normal(const Mesh& m, std::size_t f);
/// face_normal() scaled to length 1 (a degenerate face gives NaNs).
std::array<double, 3> unit_face_normal(const Mesh& m, std::size_t f);

/// The defaults with `levels` levels, uniform (every edge split) or adaptive.
RefineOptions refine_options(int levels, bool uniform);

/// Signed volume (positive for outward-oriented closed meshes).
double signed_volume(const Mesh& m);
/// V - E + F.
long euler_characteristic(const Mesh& m);
/// Edges with exactly one face, and edges with faces not in opposite orientation.
std::size_t count_boundary_edges(const Mesh& m);
std::size_t count_bad_edges(const Mesh& m);

/// True when the run was started with --update-golden (or MESHPOST_UPDATE_GOLDEN set):
/// Golden.* rewrites fixtures/golden/ instead of comparing with it (test_main.cpp).
bool update_golden_requested();

/// ../shared/models/<rel>, or "" if the shared models are absent.
std::filesystem::path shared_model(const std::string& rel);

/// Writes `text` to `p` as it is (binary mode: no newline translation).
inline void write_text(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

/// The unit cube as OBJ text, 8 vertices and 12 outward triangles, without normals
/// (so no creaseAngle and no per-corner normal seams).
inline constexpr const char* kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
    "f 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";

}  // namespace meshpost::test
