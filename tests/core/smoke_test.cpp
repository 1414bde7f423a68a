// SPDX-License-Identifier: Apache-2.0
#include <gtest/gtest.h>

#include "meshpost/meshpost.h"
TEST(Smoke, Builds) {
    EXPECT_EQ(meshpost::format_from_extension("a.wrl.gz"), meshpost::Format::Vrml);
}
