// SPDX-License-Identifier: Apache-2.0
// Internal: our own OBJ, PLY, STL and OFF readers (mesh_formats.cpp dispatches to
// them), and the attribute-channel construction they share. Each gives the Mesh the
// former path gave -- Draco's decoders + mesh_from_draco for OBJ, PLY and binary STL,
// OpenMesh for OFF and ASCII STL -- which tests/io/mesh_formats/readers_test.cpp
// checks on every fixture and shared model. Bounds-checked throughout: no decoder
// process is needed. Errors name file:line:column (text) or the byte offset (binary).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "io/formats.h"
#include "meshpost/mesh.h"

namespace meshpost::detail {

/// Wavefront OBJ: v, vt (u v), vn, f with v, v/vt, v//vn, v/vt/vn and negative
/// (relative) indices; polygons fan-triangulated (v0, vi, vi+1). usemtl and o give
/// the Generic channels Draco's ObjDecoder gave (material and object numbers, in
/// first-use order). Other statements are skipped.
Result<Mesh> read_obj(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

/// PLY, ASCII or binary: x y z, nx ny nz, red green blue alpha and the face
/// vertex_indices list (fan-triangulated); bit-identical positions merged (seams:
/// the other properties kept per corner; vertices equal in every property read
/// reported as a Repair), other properties reported as not read.
Result<Mesh> read_ply(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

/// STL: binary (NORMAL from the facet normals) or ASCII ("solid" and a "facet"
/// in the first 512 bytes; positions only); corners welded by identical position.
Result<Mesh> read_stl(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

/// Whether read_stl takes these bytes for ASCII STL.
bool is_ascii_stl(std::span<const std::uint8_t> bytes);

/// ASCII OFF ([ST][C][N]OFF): positions, NORMAL (N) and COLOR_0 (C) per vertex,
/// polygons fan-triangulated (reported as a Note).
Result<Mesh> read_off(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

class OutputSink;
/// Writes `mesh` as ASCII OFF into `out` (attributes are not written: a Loss).
/// The caller flushes the sink.
Status write_off(const Mesh& mesh, Diagnostics& diagnostics, OutputSink& out);

/// A channel built as mesh_from_draco built it from Draco's point model. `values`:
/// `count` values of `comps` floats. Points p (0 <= p < point_vertex.size()) use
/// value point_value[p] at vertex point_vertex[p]; corner c uses corner_value[c].
/// Bit-identical values become one (first-occurrence order); the channel is per
/// vertex when every point of a vertex uses the same value (a vertex without a point
/// gets zeros), else per corner.
AttributeChannel channel_like_draco(std::string name, AttributeKind kind, int comps,
                                    std::vector<float> values,
                                    std::span<const std::uint32_t> point_vertex,
                                    std::span<const std::uint32_t> point_value,
                                    std::span<const std::uint32_t> corner_value,
                                    std::size_t vertex_count);

/// Numbers `count` values of `comps` floats by bit-identical equality in order of
/// first occurrence (canon[i] = number of value i); returns the distinct count.
std::uint32_t number_equal_floats(const float* values, std::size_t count, int comps,
                                  std::vector<std::uint32_t>& canon);

}  // namespace meshpost::detail
