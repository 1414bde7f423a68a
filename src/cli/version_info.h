// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <string>

namespace meshpost::cli {

/// "meshpost 0.1.0 (commit abc123)\nDraco 1.5.5, OpenMesh 9.0, zlib 1.2.13".
std::string version_text();

}  // namespace meshpost::cli
