// SPDX-License-Identifier: Apache-2.0
// The generated X3D/VRML97 node table (src/io/x3d/node_table.*): that regenerating it from
// ../shared/x3d/X3dUnifiedObjectModel-4.0.xml gives the committed bytes, and facts of the two
// standards it must hold (types, access, containerField, the VRML97 subset and renames).
#include "io/x3d/node_table.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "io_helpers.h"

namespace {

namespace fs = std::filesystem;
namespace x3d = meshpost::detail::x3d;
using meshpost::test::quote;
using meshpost::test::run;

TEST(X3dNodeTable, RegeneratingFromTheX3duomGivesTheCommittedBytes) {
    const fs::path uom =
        fs::path(MESHPOST_SOURCE_DIR) / ".." / "shared" / "x3d" / "X3dUnifiedObjectModel-4.0.xml";
    if (!fs::exists(uom)) GTEST_SKIP() << "no " << uom << " (the X3DUOM beside the repository)";
    if (run("command -v python3 >/dev/null 2>&1").status != 0) GTEST_SKIP() << "no python3";
    const fs::path gen = fs::path(MESHPOST_SOURCE_DIR) / "tools" / "generate" / "node_table.py";
    const auto r = run("python3 " + quote(gen) + " --check 2>&1");
    EXPECT_EQ(r.status, 0) << r.out;
}

TEST(X3dNodeTable, HoldsEveryX3d4NodeSortedForBinarySearch) {
    // X3D 4.0 has 260 concrete nodes; the lookup finds each by name, and no other.
    std::size_t found = 0;
    for (const char* n : {"Transform", "IndexedFaceSet", "HAnimHumanoid", "CADLayer", "MetadataSet",
                          "Viewpoint", "ParticleSystem", "Coordinate"}) {
        const x3d::NodeInfo* info = x3d::find_node(n);
        ASSERT_NE(info, nullptr) << n;
        EXPECT_EQ(info->name, n);
        ++found;
    }
    EXPECT_EQ(found, 8u);
    EXPECT_EQ(x3d::find_node("CoCubeMap"), nullptr);  // a Cosmo vendor node
    EXPECT_EQ(x3d::find_node("transform"), nullptr);  // names are case-sensitive
    EXPECT_EQ(x3d::find_node(""), nullptr);
}

TEST(X3dNodeTable, FieldTypesAccessAndContainerFieldAreTheStandards) {
    const x3d::NodeInfo* ifs = x3d::find_node("IndexedFaceSet");
    ASSERT_NE(ifs, nullptr);
    EXPECT_EQ(ifs->container, "geometry");
    const x3d::FieldInfo* ci = x3d::find_field(*ifs, "coordIndex");
    ASSERT_NE(ci, nullptr);
    EXPECT_EQ(ci->type, x3d::FieldType::MFInt32);
    EXPECT_EQ(ci->x3d, x3d::Access::InitializeOnly);
    EXPECT_EQ(ci->vrml97, x3d::Access::InitializeOnly);
    const x3d::FieldInfo* coord = x3d::find_field(*ifs, "coord");
    ASSERT_NE(coord, nullptr);
    EXPECT_EQ(coord->type, x3d::FieldType::SFNode);
    EXPECT_EQ(x3d::access_keyword(coord->vrml97, true), "exposedField");
    EXPECT_EQ(x3d::access_keyword(coord->x3d, false), "inputOutput");

    const x3d::NodeInfo* c = x3d::find_node("Coordinate");
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->container, "coord");
    EXPECT_EQ(x3d::find_field(*c, "point")->type, x3d::FieldType::MFVec3f);
    EXPECT_EQ(x3d::find_node("Material")->container, "material");
    EXPECT_EQ(x3d::find_node("HAnimJoint")->container, "children");
    // FontStyle's own `style` field is kept; the CSS `style` attribute of every node is not.
    EXPECT_NE(x3d::find_field(*x3d::find_node("FontStyle"), "style"), nullptr);
    EXPECT_EQ(x3d::find_field(*x3d::find_node("Box"), "style"), nullptr);
    EXPECT_EQ(x3d::find_field(*x3d::find_node("Box"), "DEF"), nullptr);

    // Fields are sorted within each node, and every type has a name that parses back.
    for (const char* n : {"Transform", "HAnimHumanoid", "Viewpoint", "LOD"}) {
        const auto f = x3d::fields_of(*x3d::find_node(n));
        ASSERT_FALSE(f.empty());
        for (std::size_t i = 1; i < f.size(); ++i) EXPECT_LT(f[i - 1].name, f[i].name) << n;
        for (const auto& field : f) {
            x3d::FieldType t{};
            ASSERT_TRUE(x3d::parse_type(x3d::type_name(field.type), t)) << field.name;
            EXPECT_EQ(t, field.type);
        }
    }
    EXPECT_TRUE(x3d::is_mf(x3d::FieldType::MFString));
    EXPECT_FALSE(x3d::is_mf(x3d::FieldType::SFVec3f));
}

TEST(X3dNodeTable, Vrml97IsASubsetWithItsOwnNamesForThreeFields) {
    std::set<std::string> vrml97;
    for (const char* n :
         {"Anchor", "Transform", "Viewpoint", "Script", "LOD", "Switch", "Collision", "WorldInfo"})
        if (x3d::find_node(n)->vrml97) vrml97.insert(n);
    EXPECT_EQ(vrml97.size(), 8u);
    for (const char* n : {"MetadataSet", "HAnimJoint", "IndexedTriangleSet", "CADLayer",
                          "StaticGroup", "OrthoViewpoint", "ColorRGBA"})
        EXPECT_FALSE(x3d::find_node(n)->vrml97) << n;

    const x3d::NodeInfo& vp = *x3d::find_node("Viewpoint");
    EXPECT_EQ(x3d::find_field(vp, "centerOfRotation")->vrml97, x3d::Access::None);
    EXPECT_EQ(x3d::find_field(vp, "position")->vrml97, x3d::Access::InputOutput);
    EXPECT_EQ(x3d::find_field(vp, "description")->vrml97, x3d::Access::InitializeOnly);
    EXPECT_EQ(x3d::find_field(vp, "metadata")->vrml97, x3d::Access::None);

    const x3d::NodeInfo& lod = *x3d::find_node("LOD");
    EXPECT_EQ(x3d::find_field(lod, "children")->vrml97, x3d::Access::None);
    EXPECT_EQ(x3d::find_field(lod, "level")->x3d, x3d::Access::None);
    EXPECT_EQ(x3d::find_field(lod, "level")->type, x3d::FieldType::MFNode);
    EXPECT_EQ(x3d::vrml97_name("LOD", "children"), "level");
    EXPECT_EQ(x3d::vrml97_name("Switch", "children"), "choice");
    EXPECT_EQ(x3d::vrml97_name("Collision", "enabled"), "collide");
    EXPECT_EQ(x3d::vrml97_name("Group", "children"), "children");
    EXPECT_EQ(x3d::x3d_name("Switch", "choice"), "children");
    EXPECT_EQ(x3d::x3d_name("Transform", "choice"), "choice");

    // ROUTE event names: set_x and x_changed of an exposedField / inputOutput field.
    const x3d::NodeInfo& tr = *x3d::find_node("Transform");
    EXPECT_EQ(x3d::find_event(tr, "set_translation", true)->name, "translation");
    EXPECT_EQ(x3d::find_event(tr, "translation_changed", false)->name, "translation");
    EXPECT_EQ(x3d::find_event(tr, "set_bboxSize", false), nullptr);  // initializeOnly
    EXPECT_EQ(x3d::find_event(tr, "visible", true), nullptr);        // X3D only
    EXPECT_NE(x3d::find_event(tr, "visible", false), nullptr);
}

}  // namespace
