// Output and input format names as the command line spells them.
#pragma once

#include <string>

#include "meshpost/io.h"

namespace meshpost::cli {

/// A format name (glb, wrl, vrml97, x3d.gz, ...) or "" -> Format::Auto.
Format parse_format(const std::string& s);
/// The file extension written for a format in batch mode.
const char* extension_for(Format f);

}  // namespace meshpost::cli
