// SPDX-License-Identifier: Apache-2.0
// Conversion of passthrough nodes (Viewpoint, lights, Background, sensors,
// interpolators, ROUTE, ...) between the classic and the XML encodings, so that a
// .wrl -> .x3d conversion keeps them. Without the X3D field types the mapping
// relies on the value's form and on small tables of MFString / MF-number fields;
// what it cannot map for sure (PROTO, Script interface declarations, IS) is
// refused, and the writer reports that node as lost.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace meshpost::detail {

/// DEF name -> node type of the nodes an output has written so far.
using DefTypes = std::map<std::string, std::string, std::less<>>;

/// Classic node or ROUTE text -> one X3D XML element; nullopt if not convertible.
/// A USE of a name the text does not DEF takes its element name from `defined` (nodes
/// written before it, elsewhere in the file); without it, or not there, not convertible.
std::optional<std::string> classic_to_xml(std::string_view text, const DefTypes* defined = nullptr);

/// One X3D XML element -> classic text (`vrml97`: VRML97 field names such as
/// Switch.choice and LOD.level); nullopt if not convertible.
std::optional<std::string> xml_to_classic(std::string_view text, bool vrml97);

}  // namespace meshpost::detail

#include <cstddef>
#include <set>

namespace meshpost::detail {

/// What VRML97 output drops of kept X3D classic text (vrml97_filter), gathered over a
/// whole output so that one warning names it all.
struct Vrml97Filter {
    /// PROTO and EXTERNPROTO names of the scene: instances of these are not judged by the
    /// node table (xj3d DiamondManLOA declares PROTO HAnimHumanoid).
    std::set<std::string, std::less<>> protos;
    std::map<std::string, std::string, std::less<>> def_types;  ///< DEF name -> node type
    std::set<std::string, std::less<>> dropped_defs;            ///< DEFs of dropped nodes
    /// "Node" or "Node.field" -> how many were dropped ("USE Node" for a USE of one).
    std::map<std::string, std::size_t, std::less<>> dropped;
    std::size_t renamed = 0;  ///< fields written under their VRML97 name (LOD.level, ...)

    /// One message naming what was dropped, counted; "" if nothing was.
    std::string summary() const;
};

/// Notes the PROTO / EXTERNPROTO names that classic `text` declares.
void note_protos(std::string_view text, Vrml97Filter& filter);

/// Classic text (a node, a ROUTE, a PROTO) as VRML97: nodes and fields that VRML97 does not
/// have (by the node table) are removed, renamed fields get their VRML97 name, ROUTEs from
/// or to a removed node or field are removed. Nodes of unknown type (PROTO instances,
/// vendor nodes) keep their fields. Text that does not tokenize is returned unchanged.
std::string vrml97_filter(std::string_view text, Vrml97Filter& filter);

/// The same for a list of fields of a node of `type` (a grouping node's kept fields).
std::string vrml97_filter_fields(std::string_view type, std::string_view fields,
                                 Vrml97Filter& filter);

}  // namespace meshpost::detail
