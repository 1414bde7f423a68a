// SPDX-License-Identifier: Apache-2.0
// The test executable's main: GoogleTest's flags, plus --update-golden (as draco's
// --update_golden_files), which makes Golden.* rewrite fixtures/golden/ instead of
// comparing with it. MESHPOST_UPDATE_GOLDEN=1 in the environment does the same, for
// runs through ctest.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#include "helpers.h"

namespace meshpost::test {
namespace {
bool g_update_golden = false;
}  // namespace

bool update_golden_requested() {
    return g_update_golden || std::getenv("MESHPOST_UPDATE_GOLDEN") != nullptr;
}

}  // namespace meshpost::test

int main(int argc, char** argv) {
    // Take --update-golden out before GoogleTest sees the arguments (it would reject it).
    int kept = 1;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--update-golden") == 0) {
            meshpost::test::g_update_golden = true;
        } else {
            argv[kept++] = argv[i];
        }
    }
    argc = kept;
    testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
