// Internal: a whole scene as one mesh, for single-mesh formats (OBJ, PLY, OFF, STL,
// raw .drc). Node transforms are applied to every instance of a shape.
#pragma once

#include <cstdint>
#include <string>

#include "meshpost/scene.h"

namespace meshpost::detail {

/// Merges every triangle shape instance (transforms applied; normals by the
/// inverse transpose) into one mesh. A scene of one untransformed shape is returned
/// as is. Channels kept only if every merged shape has one of that name and size;
/// whatever is not carried (other channels, materials, textures, point/line shapes,
/// scene structure) is reported to `diagnostics` as a Loss naming `format_name`.
/// \return InvalidMesh on a node cycle or an out-of-range node/shape index.
/// What unsharing the scene's DAG costs: node copies (glTF, whose nodes form a
/// forest) and flattened triangle faces (single-mesh formats). Saturates instead of
/// overflowing; a node on a cycle counts once. Linear in nodes + edges, so a
/// DEF/USE doubling chain 30 levels deep (ROBUSTNESS V10) is counted, not walked.
struct InstanceCount {
    std::uint64_t nodes = 0;
    std::uint64_t faces = 0;
};
InstanceCount count_instances(const Scene& scene);

/// Budgets checked with count_instances before unsharing (ROBUSTNESS.md table).
inline constexpr std::uint64_t kMaxUnsharedNodes = 1'000'000;
inline constexpr std::uint64_t kMaxFlattenedFaces = 20'000'000;

Result<Mesh> flatten_scene(const Scene& scene, const std::string& format_name,
                           Diagnostics& diagnostics);

}  // namespace meshpost::detail
