// SPDX-License-Identifier: Apache-2.0
// Internal: plain glTF triangle primitives read straight from their accessors
// (src/io/gltf_direct.cpp).
//
// Draco's scene decoder turns every primitive into a triangle soup, one point per
// corner, and hashes it back together (DeduplicateAttributeValues/PointIds): for a
// 20 MB GLB of 1.1M faces that is most of 1.8 s and 230 MB. The glTF reader still
// lets Draco decode the scene (materials, textures, nodes, Draco-compressed
// primitives), but each plain primitive whose attributes this file reads exactly
// as Draco would is read here, and Draco sees in its place a one-triangle
// placeholder that names it.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "io/formats.h"
#include "meshpost/mesh.h"

namespace draco {
class Mesh;
}

namespace meshpost::detail {

struct DirectGeometry {
    std::vector<Mesh> meshes;  ///< by placeholder id
    /// The placeholders' data: a buffer the caller adds to the document, at the
    /// index it passed to take_plain_primitives.
    std::vector<std::uint8_t> placeholder_bytes;
    float mark_y = 0, mark_z = 0;  ///< y and z of each placeholder's first vertex
};

/// Reads every plain (not Draco-compressed) TRIANGLES primitive of `doc` whose
/// attributes are among POSITION, NORMAL, TEXCOORD_0/1 (float) and COLOR_0 (float,
/// unsigned byte or short), giving the mesh Draco's decoder and mesh_from_draco
/// would give: vertices in order of first use, texture coordinates flipped to
/// Draco's v-up convention, normals unit length, unused vertices dropped, names
/// Draco ignores ignored. Each such primitive is replaced in `doc` by a placeholder
/// whose data is in buffer `buffer_index`. Other primitives are left to Draco.
/// Buffers are as the checking pass validated them (ranges, index values).
Result<DirectGeometry> take_plain_primitives(nlohmann::json& doc,
                                             std::span<const std::vector<std::uint8_t>> buffers,
                                             std::uint64_t buffer_index, const ReadContext& ctx);

/// FNV-1a over a face count and a set of positions (bit patterns, sorted, distinct,
/// -0 as +0): how a mesh of Draco's scene decode is matched with the primitive or
/// payload it came from (Draco may merge and reorder points, never move them).
std::uint64_t position_set_fingerprint(std::vector<std::array<std::uint32_t, 3>> points,
                                       std::uint64_t faces);

/// position_set_fingerprint of the positions the faces of plain primitive `prim` use
/// (float POSITION; unsigned indices or none), as Draco's decoder would give them;
/// nullopt if this is not such a primitive.
std::optional<std::uint64_t> plain_position_fingerprint(
    const nlohmann::json& doc, const nlohmann::json& prim,
    std::span<const std::vector<std::uint8_t>> buffers);

/// Whether one of dm's first three positions carries g's mark (a placeholder,
/// changed or not).
bool looks_like_placeholder(const draco::Mesh& dm, const DirectGeometry& g);

/// The id of the direct mesh that Draco's decoded `dm` stands for, if `dm` is one
/// of g's placeholders.
std::optional<std::uint32_t> placeholder_id(const draco::Mesh& dm, const DirectGeometry& g);

/// The writer's side: meshes whose accessors are written here rather than by
/// draco::GltfEncoder, which copies each value through its own buffers (about
/// 1 s of a 4.4M-face GLB). Draco encodes a placeholder in each one's place.
struct DirectOutput {
    std::vector<std::unique_ptr<draco::Mesh>> meshes;  ///< by placeholder id
    float mark_y = 0, mark_z = 0;
    DirectOutput();  ///< draws the mark
};

/// Whether GltfEncoder writes each attribute of `dm` as a plain float accessor
/// the way fill_placeholders does: one POSITION (float vec3), at most one NORMAL
/// (float vec3) and COLOR (float vec3/vec4), at most two TEX_COORD (float vec2),
/// at least one face.
bool directly_writable(const draco::Mesh& dm);

/// A mesh of 3 points and 1 face with dm's attributes, standing for mesh `id`.
std::unique_ptr<draco::Mesh> write_placeholder(const draco::Mesh& dm, std::uint32_t id,
                                               const DirectOutput& out);

/// Where a direct mesh's data goes in the BIN: its indices (attribute -1, `size`
/// bytes each) or one attribute's values, at `offset`.
struct BinRegion {
    std::uint64_t offset = 0;
    std::uint32_t mesh = 0;
    int attribute = -1;
    std::uint8_t size = 4;
};
struct DirectBin {
    std::uint64_t size = 0;  ///< bytes of the whole BIN (GltfEncoder's, then the regions)
    std::vector<BinRegion> regions;
    /// GltfEncoder's bytes of the placeholders (offset, length), zeroed in the output.
    std::vector<std::pair<std::uint64_t, std::uint64_t>> zeroed;
};

/// Points the accessors of each placeholder primitive in `doc` (as GltfEncoder
/// wrote it, its data in `bin`) at regions for its mesh's data after `bin`:
/// indices in GltfEncoder's component type rule, values per point, texture v
/// flipped back to glTF's convention, min/max recomputed where GltfEncoder wrote
/// them; buffer 0's byteLength becomes the plan's size. write_direct_bin then
/// fills a BIN of that size (in place, e.g. inside the GLB).
Result<DirectBin> fill_placeholders(nlohmann::json& doc, std::span<const std::uint8_t> bin,
                                    const DirectOutput& out, const std::string& main_name);
void write_direct_bin(const DirectBin& plan, std::span<const std::uint8_t> bin,
                      const DirectOutput& out, std::uint8_t* dst);

}  // namespace meshpost::detail
