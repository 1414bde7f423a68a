// SPDX-License-Identifier: Apache-2.0
// What --version prints: meshpost's version and the commit it was built from,
// and the versions of the libraries it links (Draco, OpenMesh, zlib).
#include "cli/version_info.h"

#include <OpenMesh/Core/System/config.h>
#include <draco/core/draco_version.h>
#include <zlib.h>

#include "meshpost/version.h"
#include "meshpost_git_commit.h"  // generated at build time (cmake/git_commit.cmake)

namespace meshpost::cli {

std::string version_text() {
    std::string s = std::string("meshpost ") + kVersion + " (commit " + MESHPOST_GIT_COMMIT + ")\n";
    s += std::string("Draco ") + draco::kDracoVersion;
    s += ", OpenMesh " + std::to_string((OM_VERSION >> 16) & 0xff) + "." +
         std::to_string((OM_VERSION >> 8) & 0xff);
    s += std::string(", zlib ") + zlibVersion();
    return s;
}

}  // namespace meshpost::cli
