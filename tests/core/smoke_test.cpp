#include <gtest/gtest.h>

#include "meshpost/meshpost.h"
TEST(Smoke, Builds) {
    EXPECT_EQ(meshpost::format_from_extension("a.wrl.gz"), meshpost::Format::Vrml);
}
