// SPDX-License-Identifier: Apache-2.0
// Typed scene fields (issue 23, review §2.6): NodeKind and the type names it stands
// for, Verbatim, Scene::source_format.
#include <gtest/gtest.h>

#include "meshpost/meshpost.h"

namespace meshpost {
namespace {

TEST(SceneFields, TypeNamesRoundTripThroughNodeKind) {
    const struct {
        const char* type;
        NodeKind kind;
    } cases[] = {
        {"Transform", NodeKind::Transform},
        {"Group", NodeKind::Group},
        {"Switch", NodeKind::Switch},
        {"LOD", NodeKind::LOD},
        {"Anchor", NodeKind::Anchor},
        {"Billboard", NodeKind::Billboard},
        {"Collision", NodeKind::Collision},
        {"StaticGroup", NodeKind::StaticGroup},
        {"Shape", NodeKind::Shape},
        {"ROUTE", NodeKind::Statement},
        {"PROTO", NodeKind::Statement},
        {"COMPONENT", NodeKind::Statement},
        {"ProtoDeclare", NodeKind::Statement},
        {"Viewpoint", NodeKind::Passthrough},
        {"USE", NodeKind::Passthrough},
        {"MyProtoInstance", NodeKind::Passthrough},
    };
    for (const auto& c : cases) {
        Node n;
        n.type = "stale";
        set_type(n, c.type);
        EXPECT_EQ(n.kind, c.kind) << c.type;
        EXPECT_EQ(type_name(n), c.type);
        const bool named = c.kind == NodeKind::Statement || c.kind == NodeKind::Passthrough;
        EXPECT_EQ(n.type.empty(), !named) << c.type;
    }
}

TEST(SceneFields, ReadersRecordTheFormatAndTheVerbatimSyntax) {
    const std::string wrl =
        "#VRML V2.0 utf8\nViewpoint { position 0 0 5 }\n"
        "Switch { whichChoice 0 choice [ Shape { geometry IndexedFaceSet {\n"
        "  coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 -1 ] } } ] }\n";
    const auto r = read_scene(
        std::span(reinterpret_cast<const std::uint8_t*>(wrl.data()), wrl.size()), "t.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.source_format, Format::Vrml);
    const Node& view = r->scene.nodes[r->scene.roots[0]];
    EXPECT_EQ(view.kind, NodeKind::Passthrough);
    EXPECT_EQ(type_name(view), "Viewpoint");
    ASSERT_TRUE(view.verbatim);
    EXPECT_EQ(view.verbatim->syntax, Format::Vrml);
    EXPECT_NE(view.verbatim->text.find("position"), std::string::npos);
    const Node& sw = r->scene.nodes[r->scene.roots[1]];
    EXPECT_EQ(sw.kind, NodeKind::Switch);
    EXPECT_FALSE(sw.verbatim);
    ASSERT_TRUE(sw.extra_fields);
    EXPECT_EQ(sw.extra_fields->syntax, Format::Vrml);
    EXPECT_NE(sw.extra_fields->text.find("whichChoice"), std::string::npos);
}

}  // namespace
}  // namespace meshpost
