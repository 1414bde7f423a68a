// SPDX-License-Identifier: Apache-2.0
// Conversion of passthrough nodes (Viewpoint, lights, Background, sensors,
// interpolators, ROUTE, ...) between the classic and the XML encodings, so that a
// .wrl -> .x3d conversion keeps them. Without the X3D field types the mapping
// relies on the value's form and on small tables of MFString / MF-number fields;
// what it cannot map for sure (PROTO, Script interface declarations, IS) is
// refused, and the writer reports that node as lost.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace meshpost::detail {

/// Classic node or ROUTE text -> one X3D XML element; nullopt if not convertible.
std::optional<std::string> classic_to_xml(std::string_view text);

/// One X3D XML element -> classic text (`vrml97`: VRML97 field names such as
/// Switch.choice and LOD.level); nullopt if not convertible.
std::optional<std::string> xml_to_classic(std::string_view text, bool vrml97);

}  // namespace meshpost::detail
