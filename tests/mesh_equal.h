// SPDX-License-Identifier: Apache-2.0
// One field-by-field mesh comparison for the tests that expect two paths (decoded in
// the sandbox or in process, wire round trips, ...) to give the very same Mesh.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <cstring>

#include "meshpost/mesh.h"

namespace meshpost::test {

/// Positions bit for bit, indices, and every channel's name, kind, binding,
/// components, values and indices.
inline void expect_same_mesh(const Mesh& a, const Mesh& b) {
    ASSERT_EQ(a.positions.size(), b.positions.size());
    EXPECT_EQ(
        0, std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(Vec3f)));
    EXPECT_EQ(a.indices, b.indices);
    ASSERT_EQ(a.attributes.size(), b.attributes.size());
    for (std::size_t i = 0; i < a.attributes.size(); ++i) {
        const AttributeChannel &x = a.attributes[i], &y = b.attributes[i];
        EXPECT_EQ(x.name, y.name);
        EXPECT_EQ(x.kind, y.kind);
        EXPECT_EQ(x.binding, y.binding);
        EXPECT_EQ(x.components, y.components);
        EXPECT_EQ(x.values, y.values);
        EXPECT_EQ(x.indices, y.indices);
    }
}

}  // namespace meshpost::test
