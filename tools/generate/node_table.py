#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Generates src/io/x3d/node_table.{h,cpp}, the X3D/VRML97 node table, from Web3D's
X3D Unified Object Model (../shared/x3d/X3dUnifiedObjectModel-4.0.xml: every X3D 4.0 node,
each field's name, type and accessType, the node's default containerField) and the VRML97
node reference below (ISO/IEC 14772-1 section 6: which nodes and fields VRML97 has, their
exposedField/eventIn/eventOut/field, and the three fields VRML97 names differently).

    tools/generate/node_table.py            # rewrite the two files
    tools/generate/node_table.py --check    # exit 1 if they differ from what it would write

The output is deterministic (sorted, no dates), so a regeneration gives the same bytes;
tests/io/x3d/node_table_test.cpp runs --check. The VRML97 list is checked against the
X3DUOM: every VRML97 field must be an X3D field of the same node (or one of RENAMED).
"""
import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
UOM = ROOT.parent / "shared" / "x3d" / "X3dUnifiedObjectModel-4.0.xml"
OUT_H = ROOT / "src" / "io" / "x3d" / "node_table.h"
OUT_CPP = ROOT / "src" / "io" / "x3d" / "node_table.cpp"

# XML attributes of every element that are not fields of the node.
NOT_FIELDS = {"DEF", "USE", "class", "id", "style", "IS", "containerField"}

# VRML97 (ISO/IEC 14772-1:1997, 6 Node reference): node -> access -> field names.
# eventIn / eventOut / exposedField / field; types are the X3D ones (same names, same types)
# except for RENAMED.
VRML97 = {
    "Anchor": {"eventIn": "addChildren removeChildren",
               "exposedField": "children description parameter url",
               "field": "bboxCenter bboxSize"},
    "Appearance": {"exposedField": "material texture textureTransform"},
    "AudioClip": {"exposedField": "description loop pitch startTime stopTime url",
                  "eventOut": "duration_changed isActive"},
    "Background": {"eventIn": "set_bind",
                   "exposedField": "groundAngle groundColor backUrl bottomUrl frontUrl leftUrl "
                                   "rightUrl topUrl skyAngle skyColor",
                   "eventOut": "isBound"},
    "Billboard": {"eventIn": "addChildren removeChildren",
                  "exposedField": "axisOfRotation children", "field": "bboxCenter bboxSize"},
    "Box": {"field": "size"},
    "Collision": {"eventIn": "addChildren removeChildren", "exposedField": "children collide",
                  "field": "bboxCenter bboxSize proxy", "eventOut": "collideTime"},
    "Color": {"exposedField": "color"},
    "ColorInterpolator": {"eventIn": "set_fraction", "exposedField": "key keyValue",
                          "eventOut": "value_changed"},
    "Cone": {"field": "bottomRadius height side bottom"},
    "Coordinate": {"exposedField": "point"},
    "CoordinateInterpolator": {"eventIn": "set_fraction", "exposedField": "key keyValue",
                               "eventOut": "value_changed"},
    "Cylinder": {"field": "bottom height radius side top"},
    "CylinderSensor": {"exposedField": "autoOffset diskAngle enabled maxAngle minAngle offset",
                       "eventOut": "isActive rotation_changed trackPoint_changed"},
    "DirectionalLight": {"exposedField": "ambientIntensity color direction intensity on"},
    "ElevationGrid": {"eventIn": "set_height", "exposedField": "color normal texCoord",
                      "field": "height ccw colorPerVertex creaseAngle normalPerVertex solid "
                               "xDimension xSpacing zDimension zSpacing"},
    "Extrusion": {"eventIn": "set_crossSection set_orientation set_scale set_spine",
                  "field": "beginCap ccw convex creaseAngle crossSection endCap orientation "
                           "scale solid spine"},
    "Fog": {"exposedField": "color fogType visibilityRange", "eventIn": "set_bind",
            "eventOut": "isBound"},
    "FontStyle": {"field": "family horizontal justify language leftToRight size spacing style "
                           "topToBottom"},
    "Group": {"eventIn": "addChildren removeChildren", "exposedField": "children",
              "field": "bboxCenter bboxSize"},
    "ImageTexture": {"exposedField": "url", "field": "repeatS repeatT"},
    "IndexedFaceSet": {"eventIn": "set_colorIndex set_coordIndex set_normalIndex "
                                  "set_texCoordIndex",
                       "exposedField": "color coord normal texCoord",
                       "field": "ccw colorIndex colorPerVertex convex coordIndex creaseAngle "
                                "normalIndex normalPerVertex solid texCoordIndex"},
    "IndexedLineSet": {"eventIn": "set_colorIndex set_coordIndex",
                       "exposedField": "color coord",
                       "field": "colorIndex colorPerVertex coordIndex"},
    "Inline": {"exposedField": "url", "field": "bboxCenter bboxSize"},
    "LOD": {"exposedField": "level", "field": "center range"},
    "Material": {"exposedField": "ambientIntensity diffuseColor emissiveColor shininess "
                                 "specularColor transparency"},
    "MovieTexture": {"exposedField": "loop speed startTime stopTime url",
                     "field": "repeatS repeatT", "eventOut": "duration_changed isActive"},
    "NavigationInfo": {"eventIn": "set_bind",
                       "exposedField": "avatarSize headlight speed type visibilityLimit",
                       "eventOut": "isBound"},
    "Normal": {"exposedField": "vector"},
    "NormalInterpolator": {"eventIn": "set_fraction", "exposedField": "key keyValue",
                           "eventOut": "value_changed"},
    "OrientationInterpolator": {"eventIn": "set_fraction", "exposedField": "key keyValue",
                                "eventOut": "value_changed"},
    "PixelTexture": {"exposedField": "image", "field": "repeatS repeatT"},
    "PlaneSensor": {"exposedField": "autoOffset enabled maxPosition minPosition offset",
                    "eventOut": "isActive trackPoint_changed translation_changed"},
    "PointLight": {"exposedField": "ambientIntensity attenuation color intensity location on "
                                   "radius"},
    "PointSet": {"exposedField": "color coord"},
    "PositionInterpolator": {"eventIn": "set_fraction", "exposedField": "key keyValue",
                             "eventOut": "value_changed"},
    "ProximitySensor": {"exposedField": "center size enabled",
                        "eventOut": "isActive position_changed orientation_changed enterTime "
                                    "exitTime"},
    "ScalarInterpolator": {"eventIn": "set_fraction", "exposedField": "key keyValue",
                           "eventOut": "value_changed"},
    "Script": {"exposedField": "url", "field": "directOutput mustEvaluate"},
    "Shape": {"exposedField": "appearance geometry"},
    "Sound": {"exposedField": "direction intensity location maxBack maxFront minBack minFront "
                              "priority source",
              "field": "spatialize"},
    "Sphere": {"field": "radius"},
    "SphereSensor": {"exposedField": "autoOffset enabled offset",
                     "eventOut": "isActive rotation_changed trackPoint_changed"},
    "SpotLight": {"exposedField": "ambientIntensity attenuation beamWidth color cutOffAngle "
                                  "direction intensity location on radius"},
    "Switch": {"exposedField": "choice whichChoice"},
    "Text": {"exposedField": "string fontStyle length maxExtent"},
    "TextureCoordinate": {"exposedField": "point"},
    "TextureTransform": {"exposedField": "center rotation scale translation"},
    "TimeSensor": {"exposedField": "cycleInterval enabled loop startTime stopTime",
                   "eventOut": "cycleTime fraction_changed isActive time"},
    "TouchSensor": {"exposedField": "enabled",
                    "eventOut": "hitNormal_changed hitPoint_changed hitTexCoord_changed isActive "
                                "isOver touchTime"},
    "Transform": {"eventIn": "addChildren removeChildren",
                  "exposedField": "center children rotation scale scaleOrientation translation",
                  "field": "bboxCenter bboxSize"},
    "Viewpoint": {"eventIn": "set_bind", "exposedField": "fieldOfView jump orientation position",
                  "field": "description", "eventOut": "bindTime isBound"},
    "VisibilitySensor": {"exposedField": "center enabled size",
                         "eventOut": "enterTime exitTime isActive"},
    "WorldInfo": {"field": "info title"},
}

# VRML97 field name -> the X3D field it became (node, VRML97 name, X3D name).
RENAMED = [("Collision", "collide", "enabled"), ("LOD", "level", "children"),
           ("Switch", "choice", "children")]

ACCESS_X3D = {"initializeOnly": "InitializeOnly", "inputOnly": "InputOnly",
              "outputOnly": "OutputOnly", "inputOutput": "InputOutput"}
ACCESS_VRML = {"field": "InitializeOnly", "eventIn": "InputOnly", "eventOut": "OutputOnly",
               "exposedField": "InputOutput"}


def read_uom(path):
    root = ET.parse(path).getroot()
    nodes = {}
    for n in root.find("ConcreteNodes"):
        idf = n.find("InterfaceDefinition")
        fields = {}
        for f in idf.findall("field"):
            name = f.get("name")
            # FontStyle.style is a field; the `style` every node inherits is CSS.
            if name in NOT_FIELDS and (name == "IS" or f.get("inheritedFrom") == "X3DNode"):
                continue
            t = f.get("type")
            if t.startswith("xs:"):
                t = "SFString"  # VertexAttribute.name (xs:NMTOKEN)
            fields[name] = (t, ACCESS_X3D[f.get("accessType")])
        cf = idf.find("containerField")
        comp = idf.find("componentInfo")
        nodes[n.get("name")] = {
            "fields": fields,
            "container": cf.get("default") if cf is not None else "children",
            "component": comp.get("name") if comp is not None else "",
        }
    types = sorted(ft.get("type") for ft in root.find("FieldTypes"))
    return nodes, types


def build(nodes):
    """Rows per node: (name, type, x3d access or None, vrml97 access or None)."""
    renamed = {(n, v): x for n, v, x in RENAMED}
    errors = []
    for node, acc in VRML97.items():
        if node not in nodes:
            errors.append("VRML97 node %s is not in the X3DUOM" % node)
    table = []
    for name in sorted(nodes):
        info = nodes[name]
        vr = {}
        for access, names in VRML97.get(name, {}).items():
            for f in names.split():
                vr[f] = ACCESS_VRML[access]
        rows = {}
        for f, (t, a) in info["fields"].items():
            rows[f] = [t, a, vr.get(f)]
        for f, a in vr.items():
            if f in rows:
                continue
            x = renamed.get((name, f))
            if x is None or x not in info["fields"]:
                errors.append("VRML97 field %s.%s is not an X3D field" % (name, f))
                continue
            rows[f] = [info["fields"][x][0], None, a]
        table.append((name, info, sorted((k,) + tuple(v) for k, v in rows.items())))
    if errors:
        sys.exit("\n".join(errors))
    return table


HEADER = """\
// SPDX-License-Identifier: Apache-2.0
// GENERATED by tools/generate/node_table.py from X3dUnifiedObjectModel-4.0.xml (Web3D's
// X3DUOM) and the VRML97 node reference; do not edit (tests/io/x3d/node_table_test.cpp
// checks that a regeneration gives these bytes).
//
// The X3D 4.0 and VRML97 node table: every node, each field's name, type and access
// (accessType in X3D, exposedField/eventIn/eventOut/field in VRML97), and the node's
// default containerField. A field that only one of the two has carries no access for the
// other; the three VRML97 fields with another X3D name (LOD.level and Switch.choice are
// X3D children, Collision.collide is X3D enabled) are listed under their VRML97 name too.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace meshpost::detail::x3d {

/// The X3D field types (X3DUOM FieldTypes), in alphabetical order.
enum class FieldType : std::uint8_t {
%(types)s
};

/// Field access; None: the field does not exist in that edition.
enum class Access : std::uint8_t { None, InitializeOnly, InputOnly, OutputOnly, InputOutput };

struct FieldInfo {
    std::string_view name;
    FieldType type;
    Access x3d;     ///< X3D 4.0 accessType, None for a VRML97-only name
    Access vrml97;  ///< VRML97 access, None when VRML97 has no such field
};

struct NodeInfo {
    std::string_view name;
    std::string_view container;  ///< the default containerField
    std::string_view component;  ///< X3D component (Grouping, Shape, HAnim, ...)
    std::uint16_t first_field;   ///< into the field array, sorted by name
    std::uint16_t field_count;
    bool vrml97;  ///< VRML97 has this node
};

/// The node of that type (X3D 4.0 and VRML97 names), or nullptr.
const NodeInfo* find_node(std::string_view type);
/// All fields of a node, sorted by name.
std::span<const FieldInfo> fields_of(const NodeInfo& node);
/// The field of that name (X3D or VRML97 spelling), or nullptr.
const FieldInfo* find_field(const NodeInfo& node, std::string_view name);
/// An event name of a ROUTE: the field itself, or set_x / x_changed of an inputOutput x
/// (exposedField in VRML97). nullptr if none.
const FieldInfo* find_event(const NodeInfo& node, std::string_view name, bool vrml97);

/// The field's name in VRML97 (LOD/Switch children -> level/choice, Collision enabled ->
/// collide), or `x3d_name` itself.
std::string_view vrml97_name(std::string_view node, std::string_view x3d_name);
/// The field's name in X3D (the inverse of vrml97_name).
std::string_view x3d_name(std::string_view node, std::string_view vrml97_name);

/// "SFVec3f", ...
std::string_view type_name(FieldType type);
/// The type of that name, false if it is none.
bool parse_type(std::string_view name, FieldType& type);
bool is_mf(FieldType type);
/// SFNode or MFNode.
bool is_node(FieldType type);
/// SFString or MFString.
bool is_string(FieldType type);
/// The classic keyword of an access: initializeOnly ... (X3D), field ... (VRML97).
std::string_view access_keyword(Access access, bool vrml97);

}  // namespace meshpost::detail::x3d
"""

SOURCE = """\
// SPDX-License-Identifier: Apache-2.0
// GENERATED by tools/generate/node_table.py from X3dUnifiedObjectModel-4.0.xml and the
// VRML97 node reference; do not edit. %(nodes)d nodes, %(fields)d fields.
#include "io/x3d/node_table.h"

#include <algorithm>
#include <array>

namespace meshpost::detail::x3d {
namespace {

using enum FieldType;
constexpr Access kN = Access::None;
constexpr Access kI = Access::InitializeOnly;
constexpr Access kIn = Access::InputOnly;
constexpr Access kOut = Access::OutputOnly;
constexpr Access kIO = Access::InputOutput;

// clang-format off
constexpr std::array<FieldInfo, %(fields)d> kFields = {{
%(field_rows)s
}};

constexpr std::array<NodeInfo, %(nodes)d> kNodes = {{
%(node_rows)s
}};

constexpr std::array<std::string_view, %(ntypes)d> kTypeNames = {
%(type_names)s
};

struct Rename {
    std::string_view node, vrml97, x3d;
};
constexpr std::array<Rename, %(nrenamed)d> kRenamed = {{
%(renamed)s
}};
// clang-format on

}  // namespace

const NodeInfo* find_node(std::string_view type) {
    const auto it =
        std::lower_bound(kNodes.begin(), kNodes.end(), type,
                         [](const NodeInfo& n, std::string_view t) { return n.name < t; });
    return it != kNodes.end() && it->name == type ? &*it : nullptr;
}

std::span<const FieldInfo> fields_of(const NodeInfo& node) {
    return std::span<const FieldInfo>(kFields).subspan(node.first_field, node.field_count);
}

const FieldInfo* find_field(const NodeInfo& node, std::string_view name) {
    const auto f = fields_of(node);
    const auto it =
        std::lower_bound(f.begin(), f.end(), name,
                         [](const FieldInfo& a, std::string_view n) { return a.name < n; });
    return it != f.end() && it->name == name ? &*it : nullptr;
}

const FieldInfo* find_event(const NodeInfo& node, std::string_view name, bool vrml97) {
    const auto exists = [vrml97](const FieldInfo* f) {
        return f && (vrml97 ? f->vrml97 : f->x3d) != Access::None;
    };
    if (const FieldInfo* f = find_field(node, name); exists(f)) return f;
    std::string_view base = name;
    if (base.starts_with("set_"))
        base.remove_prefix(4);
    else if (base.ends_with("_changed"))
        base.remove_suffix(8);
    else
        return nullptr;
    const FieldInfo* f = find_field(node, base);
    return exists(f) && (vrml97 ? f->vrml97 : f->x3d) == Access::InputOutput ? f : nullptr;
}

std::string_view vrml97_name(std::string_view node, std::string_view x3d_name) {
    for (const Rename& r : kRenamed)
        if (r.node == node && r.x3d == x3d_name) return r.vrml97;
    return x3d_name;
}

std::string_view x3d_name(std::string_view node, std::string_view vrml97_name) {
    for (const Rename& r : kRenamed)
        if (r.node == node && r.vrml97 == vrml97_name) return r.x3d;
    return vrml97_name;
}

std::string_view type_name(FieldType type) {
    const auto i = static_cast<std::size_t>(type);
    return i < kTypeNames.size() ? kTypeNames[i] : std::string_view();
}

bool parse_type(std::string_view name, FieldType& type) {
    const auto it = std::lower_bound(kTypeNames.begin(), kTypeNames.end(), name);
    if (it == kTypeNames.end() || *it != name) return false;
    type = static_cast<FieldType>(it - kTypeNames.begin());
    return true;
}

bool is_mf(FieldType type) { return type_name(type).starts_with("MF"); }

bool is_node(FieldType type) { return type == SFNode || type == MFNode; }

bool is_string(FieldType type) { return type == SFString || type == MFString; }

std::string_view access_keyword(Access access, bool vrml97) {
    switch (access) {
        case Access::InitializeOnly:
            return vrml97 ? "field" : "initializeOnly";
        case Access::InputOnly:
            return vrml97 ? "eventIn" : "inputOnly";
        case Access::OutputOnly:
            return vrml97 ? "eventOut" : "outputOnly";
        case Access::InputOutput:
            return vrml97 ? "exposedField" : "inputOutput";
        case Access::None:
            break;
    }
    return {};
}

}  // namespace meshpost::detail::x3d
"""

SHORT = {None: "kN", "InitializeOnly": "kI", "InputOnly": "kIn", "OutputOnly": "kOut",
         "InputOutput": "kIO"}


def render(uom):
    nodes, types = read_uom(uom)
    table = build(nodes)
    field_rows, node_rows = [], []
    first = 0
    for name, info, rows in table:
        for f, t, a, v in rows:
            field_rows.append('    {"%s", %s, %s, %s},' % (f, t, SHORT[a], SHORT[v]))
        node_rows.append('    {"%s", "%s", "%s", %d, %d, %s},' % (
            name, info["container"], info["component"], first, len(rows),
            "true" if name in VRML97 else "false"))
        first += len(rows)
    if first >= 65536:
        sys.exit("more fields than a uint16_t index holds")
    h = HEADER % {"types": "\n".join("    %s," % t for t in types)}
    cpp = SOURCE % {
        "nodes": len(table), "fields": first, "field_rows": "\n".join(field_rows),
        "node_rows": "\n".join(node_rows), "ntypes": len(types),
        "type_names": "\n".join('    "%s",' % t for t in types),
        "nrenamed": len(RENAMED),
        "renamed": "\n".join('    {"%s", "%s", "%s"},' % r for r in sorted(RENAMED)),
    }
    return h, cpp


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    ap.add_argument("--uom", default=str(UOM))
    a = ap.parse_args()
    h, cpp = render(a.uom)
    if a.check:
        bad = [str(p) for p, text in ((OUT_H, h), (OUT_CPP, cpp))
               if not p.exists() or p.read_text() != text]
        if bad:
            print("out of date (run tools/generate/node_table.py): " + ", ".join(bad))
            return 1
        return 0
    OUT_H.write_text(h)
    OUT_CPP.write_text(cpp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
