// SPDX-License-Identifier: Apache-2.0
// X3D XML reader (pugixml) and the XML writer.
#include <gtest/gtest.h>

#include <cmath>

#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

const char* kOpen =
    "<?xml version=\"1.0\"?>\n<X3D profile=\"Interchange\" version=\"3.3\">\n<Scene>\n";
const char* kClose = "</Scene>\n</X3D>\n";

}  // namespace

TEST(X3dXml, ReadsTheSameBodyAsTheVrmlFixture) {
    const auto x = read_fixture("x3d/all_fields.x3d");
    const auto v = read_fixture("wrl/all_fields.wrl");
    ASSERT_TRUE(x) << x.error().to_string();
    ASSERT_TRUE(v) << v.error().to_string();
    EXPECT_EQ(x->scene.source_format, Format::X3d);
    EXPECT_EQ(x->scene.header_comment, "all fields, XML encoding");
    expect_same_shapes(v->scene, x->scene, "wrl vs x3d");
    const Shape& s = x->scene.shapes[0];
    EXPECT_EQ(s.coord_name, "Pts");
    const Material& m = x->scene.materials[static_cast<std::size_t>(s.material)];
    EXPECT_EQ(m.name, "Red");
    EXPECT_FLOAT_EQ(m.ambient_intensity, 0.3f);
    EXPECT_FLOAT_EQ(m.shininess, 0.7f);
    ASSERT_TRUE(m.texture_transform);
    EXPECT_EQ(*m.texture_transform, (std::array<float, 9>{2, 0, 0, 0, 2, 0, 1, 0, 1}));
    EXPECT_EQ(x->scene.textures[0].uri, "wood.png");
    EXPECT_FALSE(x->scene.textures[0].repeat_s);
    // Transform fields, DEF/USE of the Shape, Switch whichChoice kept as an attribute.
    const Node* root = nullptr;
    const Node* sw = nullptr;
    for (const Node& n : x->scene.nodes) {
        if (n.name == "Root") root = &n;
        if (n.kind == NodeKind::Switch) sw = &n;
    }
    ASSERT_NE(root, nullptr);
    EXPECT_EQ(root->transform.translation, (std::array<double, 3>{1, 2, 3}));
    EXPECT_EQ(root->transform.scale, (std::array<double, 3>{2, 2, 2}));
    EXPECT_EQ(root->transform.center, (std::array<double, 3>{0.5, 0.5, 0.5}));
    EXPECT_NEAR(root->transform.rotation[3], std::sqrt(0.5), 1e-12);
    ASSERT_NE(sw, nullptr);
    EXPECT_EQ(text_of(sw->extra_fields), "whichChoice='0'");
    EXPECT_EQ(syntax_of(sw->extra_fields), Format::X3d);
    int refs = 0;
    for (const Node& n : x->scene.nodes)
        for (const std::uint32_t i : n.shapes) refs += i == 0;
    EXPECT_EQ(refs, 3);
    // ROUTEs and the Viewpoint are passthrough XML.
    int routes = 0;
    for (const Node& n : x->scene.nodes)
        routes += type_name(n) == "ROUTE" && syntax_of(n.verbatim) == Format::X3d;
    EXPECT_EQ(routes, 2);
}

TEST(X3dXml, ReadsTriangleSetsLikeTheClassicReader) {
    const auto x = read_fixture("x3d/triangle_sets.x3d");
    const auto c = read_fixture("x3d/triangle_sets.x3dv");
    ASSERT_TRUE(x) << x.error().to_string();
    ASSERT_TRUE(c) << c.error().to_string();
    expect_same_shapes(c->scene, x->scene, "x3dv vs x3d");
}

TEST(X3dXml, XmlOutputKeepsXmlPassthroughNodes) {
    const auto x = read_fixture("x3d/all_fields.x3d");
    ASSERT_TRUE(x);
    Diagnostics d;
    const auto text = encode(x->scene, Format::X3d, &d);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("<ROUTE fromNode=\"Clock\""), std::string::npos) << *text;
    EXPECT_NE(text->find("whichChoice='0'"), std::string::npos);
    EXPECT_TRUE(d.empty()) << d.front().to_string();
    const auto back = read_text(*text, "back.x3d");
    ASSERT_TRUE(back) << back.error().to_string();
    expect_same_shapes(x->scene, back->scene, "x3d -> x3d");
}

TEST(X3dXml, ConvertsXmlPassthroughNodesToClassic) {
    const auto x = read_fixture("x3d/all_fields.x3d");
    ASSERT_TRUE(x);
    for (const Format f : {Format::Vrml, Format::X3dv}) {
        Diagnostics d;
        const auto text = encode(x->scene, f, &d);
        ASSERT_TRUE(text);
        EXPECT_TRUE(d.empty()) << d.front().to_string();
        EXPECT_NE(text->find("Viewpoint { position 0 0 10 description \"front\" }"),
                  std::string::npos)
            << *text;
        EXPECT_NE(text->find("ROUTE Clock.fraction_changed TO Mover.set_fraction"),
                  std::string::npos);
        EXPECT_NE(
            text->find("DEF Mover PositionInterpolator { key [ 0 1 ] keyValue [ 1 2 3  1 3 3 ] }"),
            std::string::npos)
            << *text;
        EXPECT_NE(text->find("whichChoice 0"), std::string::npos);
        const auto back = read_text(*text, "back" + extension(f));
        ASSERT_TRUE(back) << back.error().to_string();
        expect_same_shapes(x->scene, back->scene, "x3d -> classic");
    }
}

TEST(X3dXml, AcceptsDoctypeWithoutFetchingIt) {
    // all_fields.x3d names http://www.web3d.org/...dtd; reading must not need the network.
    const auto r = read_fixture("x3d/all_fields.x3d");
    ASSERT_TRUE(r) << r.error().to_string();
}

TEST(X3dXml, RejectsMalformedXml) {
    expect_error_at(read_fixture("bad/malformed.x3d"), ErrorCode::Parse, 5, 5);
}

TEST(X3dXml, RejectsTwoScenes) {
    expect_error_at(read_fixture("bad/two_scenes.x3d"), ErrorCode::Parse, 4, 3);
}

TEST(X3dXml, RejectsMissingScene) {
    expect_error_at(read_text("<?xml version=\"1.0\"?>\n<X3D>\n<head/>\n</X3D>\n", "noscene.x3d"),
                    ErrorCode::Parse, 2, 1);
}

TEST(X3dXml, RejectsRootOtherThanX3d) {
    expect_error_at(read_text("<?xml version=\"1.0\"?>\n<html/>\n", "html.x3d"), ErrorCode::Parse,
                    2, 1);
}

TEST(X3dXml, RejectsEntityDeclarations) {
    expect_error_at(read_fixture("bad/entity.x3d"), ErrorCode::Parse, 2, 17);
}

TEST(X3dXml, RejectsIndexPastCoordCount) {
    const auto r = read_fixture("bad/index_out_of_range.x3d");
    expect_error_at(r, ErrorCode::Parse, 5, 48);
    EXPECT_EQ(r.error().message, "coordIndex[6] = 7 is past the 3 points of Coordinate \"body\"");
}

TEST(X3dXml, RejectsBadNumberInAttribute) {
    const std::string text = std::string(kOpen) + "<Transform translation=\"1 2 x3\"/>\n" + kClose;
    expect_error_at(read_text(text, "num.x3d"), ErrorCode::Parse, 4, 29);
}

TEST(X3dXml, RejectsUseOfUndefinedName) {
    const std::string text =
        std::string(kOpen) + "<Group>\n  <Shape USE=\"Nope\"/>\n</Group>\n" + kClose;
    expect_error_at(read_text(text, "use.x3d"), ErrorCode::Parse, 5, 15);
}

TEST(X3dXml, RejectsDefUseCycle) {
    const std::string text =
        std::string(kOpen) + "<Group DEF=\"A\">\n  <Group USE=\"A\"/>\n</Group>\n" + kClose;
    expect_error_at(read_text(text, "cycle.x3d"), ErrorCode::Parse, 5, 15);
}

TEST(X3dXml, RejectsDeepNesting) {
    std::string text = kOpen;
    text += nested("<Group>\n", "", "</Group>\n", 300);
    text += kClose;
    const auto r = read_text(text, "deep.x3d");
    // <Scene> is depth 0, the 256th Group depth 256; the 257th (line 260) is over.
    expect_error_at(r, ErrorCode::LimitExceeded, 260, 1);
}

TEST(X3dXml, RejectsDeepNestingInsidePassthroughNodes) {
    std::string text = kOpen;
    text += "<Unknown>\n";
    text += nested("<a>", "", "</a>", 2000);
    text += "\n</Unknown>\n";
    text += kClose;
    const auto r = read_text(text, "deep2.x3d");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded);
    EXPECT_EQ(r.error().where.line, 5u);
}

TEST(X3dXml, SniffsXmlEvenWithAnotherExtension) {
    const std::string text = std::string(kOpen) + kClose;
    const auto r = read_text(text, "really_xml.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.source_format, Format::X3d);
}

TEST(X3dXml, AcceptsCommasAndBareUrl) {
    const std::string text =
        std::string(kOpen) +
        "<Shape><Appearance><ImageTexture url=\"plain.png\"/></Appearance>"
        "<IndexedFaceSet coordIndex=\"0,1,2,-1\"><Coordinate point=\"0 0 0,1 0 0 ,0 1 0\"/>"
        "</IndexedFaceSet></Shape>\n" +
        kClose;
    const auto r = read_text(text, "commas.x3d");
    ASSERT_TRUE(r) << r.error().to_string();
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_EQ(r->scene.shapes[0].mesh.indices, (std::vector<std::uint32_t>{0, 1, 2}));
    EXPECT_EQ(r->scene.textures[0].uri, "plain.png");
}

TEST(X3dXml, MaximumNestingFitsInASmallThreadStack) {
    std::string text = kOpen;
    text += nested("<Transform>\n",
                   "<Shape><IndexedFaceSet coordIndex='0 1 2'><Coordinate point='0 0 0 1 0 0 0 "
                   "1 0'/></IndexedFaceSet></Shape>\n",
                   "</Transform>\n", 250);
    text += kClose;
    EXPECT_EQ(read_and_write_on_a_small_stack(text, "deep_ok.x3d", Format::X3d), "");
}
