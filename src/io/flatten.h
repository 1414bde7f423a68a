// Internal: a whole scene as one mesh, for single-mesh formats (OBJ, PLY, OFF, STL,
// raw .drc). Node transforms are applied to every instance of a shape.
#pragma once

#include <string>

#include "meshpost/scene.h"

namespace meshpost::detail {

/// Merges every triangle shape instance (transforms applied; normals by the
/// inverse transpose) into one mesh. A scene of one untransformed shape is returned
/// as is. Channels kept only if every merged shape has one of that name and size;
/// whatever is not carried (other channels, materials, textures, point/line shapes,
/// scene structure) is reported to `diagnostics` as a Loss naming `format_name`.
/// \return InvalidMesh on a node cycle or an out-of-range node/shape index.
Result<Mesh> flatten_scene(const Scene& scene, const std::string& format_name,
                           Diagnostics& diagnostics);

}  // namespace meshpost::detail
