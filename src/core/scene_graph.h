// SPDX-License-Identifier: Apache-2.0
// Internal: the one set of walks over a Scene's node graph (issue 23, review §2.3).
// read_scene runs check_graph once after every reader, write_scene and compare at
// their top, so the walks below need not defend themselves against bad indices or
// cycles (they still skip them, and never loop, if called on an unchecked scene).
// The policy for shapes no node reaches is documented beside Scene (scene.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/math.h"
#include "meshpost/result.h"
#include "meshpost/scene.h"

namespace meshpost::detail {

/// Ok when every root, child and shape index is in range and no node is its own
/// ancestor. InvalidMesh naming the first offending node otherwise (no location:
/// callers add the file). O(nodes + edges).
Status check_graph(const Scene& scene);

/// What unsharing the scene's DAG costs: node copies (glTF, whose nodes form a
/// forest) and flattened triangle faces (single-mesh formats), shapes no node reaches
/// included once. Saturates instead of overflowing; a node on a cycle counts once.
/// Linear in nodes + edges, so a DEF/USE doubling chain 30 levels deep (ROBUSTNESS
/// V10) is counted, not walked.
struct InstanceCount {
    std::uint64_t nodes = 0;
    std::uint64_t faces = 0;
};
InstanceCount count_instances(const Scene& scene);

/// Budgets checked with count_instances before unsharing (ROBUSTNESS.md table).
inline constexpr std::uint64_t kMaxUnsharedNodes = 1'000'000;
inline constexpr std::uint64_t kMaxFlattenedFaces = 20'000'000;

/// Shapes that no node reachable from the roots references, in index order.
std::vector<std::uint32_t> unplaced_shapes(const Scene& scene);

/// Per shape: true when it is held by a node kept as source text whose face sets the
/// X3D reader took out to refine (PROTO bodies and instance fields: Node::extras_json
/// "x3d_ifs_spans"). Only VRML/X3D writers can put them back; the single-mesh and glTF
/// writers leave them out (PROTO instances are not expanded), with a loss.
std::vector<bool> shapes_in_source_text(const Scene& scene);

/// Calls visit(shape, world) for every shape instance: depth first from each root
/// in order, a node's shapes before its children, world = parents' matrices times
/// the node's; then each of unplaced_shapes() once at the identity (the Scene
/// policy). Iterative. Every instance is visited, so check count_instances first on
/// untrusted scenes (a DEF/USE doubling chain has 2^depth of them).
void for_each_instance(const Scene& scene,
                       const std::function<void(std::uint32_t shape, const Mat4& world)>& visit);

/// True when no node has more than one parent (a root counts as one).
bool is_forest(const Scene& scene);

/// The scene with every node shared between parents copied once per parent, so
/// that it is a forest (glTF); shapes stay shared. Unreachable nodes are dropped.
/// Check count_instances(scene).nodes against kMaxUnsharedNodes first.
Scene to_forest(const Scene& scene);

/// One shape instance in world space, appended to `out`: the positions of `mesh` by
/// apply_point(world, .) (also at the identity), its faces with the vertex indices
/// offset by out's vertex count and, under a mirroring `world` (det3 < 0), each face's
/// corners 1 and 2 swapped so that it stays outward. Attributes are not touched. The
/// step of flatten() that every instance goes through, and quality's per-instance
/// parts (check_hard_surface). See instance_source_corner for the corner order.
void append_instance(Mesh& out, const Mesh& mesh, const Mat4& world);

/// The corner of the source mesh behind corner `c` of its append_instance copy (counted
/// from the copy's first corner): c itself, or with a mirroring transform the face's
/// corners 1 and 2 exchanged.
inline constexpr std::size_t instance_source_corner(std::size_t c, bool mirrored) noexcept {
    if (!mirrored) return c;
    const std::size_t k = c % 3;
    return c - k + (k == 0 ? 0 : 3 - k);
}

/// flatten() for a single-mesh writer: LimitExceeded names `format_name` and
/// suggests VRML or X3D; a scene with no triangles is an Unsupported error that says
/// what it had instead (an empty file is no output); errors name `output_name`. Every
/// diagnostic is prefixed "<format_name> output: ".
Result<Mesh> flatten_scene(const Scene& scene, const std::string& format_name,
                           const std::string& output_name, Diagnostics& diagnostics);

}  // namespace meshpost::detail
