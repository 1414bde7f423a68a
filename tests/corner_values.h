// SPDX-License-Identifier: Apache-2.0
// The value a face corner uses in an attribute channel, for the tests that check
// channels corner by corner (through core/channel.h, the library's one binding rule).
#pragma once

#include <cstddef>
#include <span>

#include "core/channel.h"
#include "meshpost/mesh.h"

namespace meshpost::test {

/// The values of channel `ch` at corner c (= 3 f + k) of `m`, whatever its binding.
inline std::span<const float> corner_value(const Mesh& m, const AttributeChannel& ch,
                                           std::size_t c) {
    return ch.value(detail::value_index(m, ch, c));
}

}  // namespace meshpost::test
