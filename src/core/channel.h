// Internal: which value of an attribute channel a face corner uses, for every
// Binding (mesh.h), in one place.
#pragma once

#include <cstddef>
#include <cstdint>

#include "meshpost/mesh.h"

namespace meshpost::detail {

/// The index into ch's values used at corner c (= 3 f + k) of `mesh`.
/// \pre validate(mesh) succeeds and ch is one of mesh's channels.
inline std::uint32_t value_index(const Mesh& mesh, const AttributeChannel& ch,
                                 std::size_t c) noexcept {
    switch (ch.binding) {
        case Binding::PerVertex:
            return mesh.indices[c];
        case Binding::PerFace:
            return ch.indices[c / 3];
        case Binding::PerCorner:
            break;
    }
    return ch.indices[c];
}

}  // namespace meshpost::detail
