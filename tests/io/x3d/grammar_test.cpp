// SPDX-License-Identifier: Apache-2.0
// Grammar cases of the classic encodings that real files use (issue 20): statements among a
// node's fields, X3D header statements, NULL nodes, number forms, block comments, headers.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "io/x3d/vrml_parser.h"
#include "io_helpers.h"
#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

const char* kTriangle =
    "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } "
    "coordIndex [ 0 1 2 -1 ] } }";

std::string vrml(const std::string& body) { return "#VRML V2.0 utf8\n" + body + "\n"; }
std::string x3dv(const std::string& body) {
    return "#X3D V3.3 utf8\nPROFILE Immersive\n" + body + "\n";
}

/// Index in scene.roots of the first root whose verbatim text starts with `prefix` (-1: none).
int root_starting_with(const Scene& s, const std::string& prefix) {
    for (std::size_t i = 0; i < s.roots.size(); ++i)
        if (text_of(s.nodes[s.roots[i]].verbatim).starts_with(prefix)) return static_cast<int>(i);
    return -1;
}

int root_of_type(const Scene& s, const std::string& type) {
    for (std::size_t i = 0; i < s.roots.size(); ++i)
        if (type_name(s.nodes[s.roots[i]]) == type) return static_cast<int>(i);
    return -1;
}

TEST(X3dGrammar, RouteAmongTheFieldsOfATransformIsKeptAfterIt) {
    // vrml-viewer-witoza/default.wrl has 36 of these ("unknown field 'ROUTE' in Transform").
    const auto r = read_text(vrml("DEF T Transform { children [ " + std::string(kTriangle) +
                                  " DEF TS TimeSensor { } ]\n"
                                  "  ROUTE TS.fraction_changed TO T.set_scale\n"
                                  "  translation 1 2 3 }"),
                             "route.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const Scene& s = r->scene;
    ASSERT_EQ(s.shapes.size(), 1u);
    const int t = root_of_type(s, "Transform");
    const int route = root_starting_with(s, "ROUTE TS.fraction_changed TO T.set_scale");
    ASSERT_GE(t, 0);
    ASSERT_GE(route, 0);
    EXPECT_LT(t, route);  // both of its nodes are defined before the ROUTE
    EXPECT_EQ(s.nodes[s.roots[static_cast<std::size_t>(t)]].transform.translation[2], 3);
    // Written back, the ROUTE follows the Transform and tovrmlx3d-style readers accept it.
    const auto text = encode(s, Format::Vrml);
    ASSERT_TRUE(text);
    const auto again = read_text(*text, "again.wrl");
    ASSERT_TRUE(again) << again.error().to_string() << "\n" << *text;
    EXPECT_GT(text->find("ROUTE TS.fraction_changed"), text->find("DEF T Transform"));
}

TEST(X3dGrammar, ProtoAndExternProtoAmongFieldsAreKeptBeforeTheirStatement) {
    const auto r = read_text(vrml("Group { PROTO Tri [ ] { " + std::string(kTriangle) +
                                  " }\n EXTERNPROTO Far [ field SFFloat x ] \"far.wrl#Far\"\n"
                                  " children [ Tri { } ] }"),
                             "proto.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const Scene& s = r->scene;
    const int proto = root_starting_with(s, "PROTO Tri");
    const int ext = root_starting_with(s, "EXTERNPROTO Far");
    const int group = root_of_type(s, "Group");
    ASSERT_GE(proto, 0);
    ASSERT_GE(ext, 0);
    ASSERT_GE(group, 0);
    EXPECT_LT(proto, group);
    EXPECT_LT(ext, group);
    const auto text = encode(s, Format::Vrml);
    ASSERT_TRUE(text);
    EXPECT_LT(text->find("PROTO Tri"), text->find("Tri { }"));
    ASSERT_TRUE(read_text(*text, "again.wrl"));
}

TEST(X3dGrammar, RouteInsideAShapeAndAnAppearance) {
    const auto r =
        read_text(vrml("DEF S Shape { ROUTE A.b TO C.d appearance Appearance { ROUTE E.f TO G.h "
                       "material Material { } } geometry IndexedFaceSet { coord Coordinate { point "
                       "[ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 -1 ] } }"),
                  "route_shape.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_GE(root_starting_with(r->scene, "ROUTE A.b TO C.d"), 0);
    EXPECT_GE(root_starting_with(r->scene, "ROUTE E.f TO G.h"), 0);
}

TEST(X3dGrammar, ComponentWithLevelInEveryTokenForm) {
    for (const char* c : {"COMPONENT CADGeometry:2", "COMPONENT H-Anim : 1",
                          "COMPONENT Geospatial: 1", "COMPONENT NURBS :4", "COMPONENT Shaders"}) {
        const auto r = read_text(x3dv(std::string(c) + "\n" + kTriangle), "component.x3dv");
        ASSERT_TRUE(r) << c << ": " << r.error().to_string();
        EXPECT_EQ(r->scene.shapes.size(), 1u) << c;
        EXPECT_EQ(root_starting_with(r->scene, "PROFILE Immersive"), 0) << c;
        EXPECT_EQ(root_starting_with(r->scene, c), 1) << c;
    }
    // A COMPONENT with a colon and no level is an error at the token after it.
    const auto bad = read_text(x3dv("COMPONENT Foo:\n" + std::string(kTriangle)), "bad.x3dv");
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().where.line, 4u) << bad.error().to_string();
}

TEST(X3dGrammar, HeaderStatementsAreKeptInClassicOutput) {
    const auto r = read_text(x3dv("COMPONENT CADGeometry:2\nUNIT length km 1000\n"
                                  "META \"creator\" \"someone\"\n" +
                                  std::string(kTriangle) +
                                  "\nDEF TG Transform { }\nEXPORT TG AS BOX\n"
                                  "IMPORT IN.BOX AS B2\n"),
                             "head.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    const auto text = encode(r->scene, Format::X3dv);
    ASSERT_TRUE(text);
    for (const char* kept :
         {"PROFILE Immersive", "COMPONENT CADGeometry:2", "UNIT length km 1000",
          "META \"creator\" \"someone\"", "EXPORT TG AS BOX", "IMPORT IN.BOX AS B2"})
        EXPECT_NE(text->find(kept), std::string::npos) << kept << "\n" << *text;
    // The header statements come before every node.
    EXPECT_LT(text->find("META"), text->find("Shape"));
}

TEST(X3dGrammar, NullInSfNodeAndMfNodeFields) {
    const auto r =
        read_text(vrml("Group { children [ NULL Shape { appearance NULL geometry IndexedFaceSet { "
                       "coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } color NULL normal NULL "
                       "texCoord NULL coordIndex [ 0 1 2 -1 ] } } NULL ] }\n"
                       "Transform { children NULL }\nShape { geometry NULL }\n"
                       "Collision { proxy NULL children [ ] }\n"
                       "Script { field SFNode n NULL field MFNode m [ ] url \"javascript:\" }"),
                  "null.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_EQ(r->scene.shapes[0].mesh.face_count(), 1u);
}

TEST(X3dGrammar, TrailingDotNumbersAndHexIntegers) {
    const auto r = read_text(
        vrml("Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0. 0. 0., 1.e6 0 0, "
             "0 1. 0, 2.E-1 +3. -0. ] } coordIndex [ 0x0 0x1 0X2 -1 0 2 0x3 -1 ] "
             "creaseAngle 1. } }"),
        "numbers.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    const Mesh& m = r->scene.shapes[0].mesh;
    ASSERT_EQ(m.positions.size(), 4u);
    EXPECT_EQ(m.positions[1].x, 1e6f);
    EXPECT_EQ(m.positions[2].y, 1.0f);
    EXPECT_EQ(m.positions[3].x, 0.2f);
    EXPECT_EQ(m.positions[3].y, 3.0f);
    EXPECT_EQ(m.face_count(), 2u);
    EXPECT_EQ(m.indices[5], 3u);
    ASSERT_TRUE(r->scene.shapes[0].crease_angle);
    EXPECT_EQ(*r->scene.shapes[0].crease_angle, 1.0f);
}

TEST(X3dGrammar, BlockCommentsInX3dClassicOnly) {
    // xj3d FoldingTrailer.x3dv and combined-demo.x3dv; a VRML97 '#/*' is a line comment.
    const auto r = read_text(x3dv("#/* a block\n  TODO: Better { textures\n ]]] */#\n" +
                                  std::string(kTriangle) + " #/* one line */# #/**/#"),
                             "block.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.size(), 1u);
    const auto line =
        read_text(vrml("#/* not a block in VRML97\n" + std::string(kTriangle)), "block.wrl");
    ASSERT_TRUE(line) << line.error().to_string();
    EXPECT_EQ(line->scene.shapes.size(), 1u);
    // Never closed: reported where it opens.
    const auto open = read_text(x3dv(std::string(kTriangle) + "\n  #/* never closed\n"), "o.x3dv");
    ASSERT_FALSE(open);
    EXPECT_EQ(open.error().where.line, 4u) << open.error().to_string();
    EXPECT_EQ(open.error().where.column, 3u) << open.error().to_string();
}

TEST(X3dGrammar, BlockCommentAcrossTheStreamingWindow) {
    // The closing "*/#" straddles windows of every small size.
    const std::string body = x3dv("#/*" + std::string(50, 'x') + "*/#\n" + kTriangle);
    for (std::size_t w = 1; w < 12; ++w)
        for (const std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{7}}) {
            ChunkedSource source(body, chunk);
            Diagnostics d;
            const ReadOptions o;
            const detail::ReadContext ctx{"w.x3dv", {}, &o, &d};
            const auto r = detail::parse_vrml_stream(source, Format::X3dv, ctx, w);
            ASSERT_TRUE(r) << w << " " << chunk << ": " << r.error().to_string();
            EXPECT_EQ(r->shapes.size(), 1u);
        }
}

TEST(X3dGrammar, HeaderWithExtraWhiteSpaceIsReadAndSaid) {
    const auto r = read_text("#VRML    V2.0 \tutf8\n" + std::string(kTriangle) + "\n", "h.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.size(), 1u);
    bool said = false;
    for (const Diagnostic& d : r->diagnostics)
        said |= d.kind == Diagnostic::Kind::Repair &&
                d.message.find("white space") != std::string::npos;
    EXPECT_TRUE(said);
    EXPECT_FALSE(read_text("#VRMLV2.0utf8\n", "bad_header5.wrl"));
}

TEST(X3dGrammar, ExportInsideAProtoBodyIsAnError) {
    const auto r = read_text(x3dv("PROTO P [ ] {\n  DEF G Group { }\n  EXPORT G AS H\n}\nP { }"),
                             "proto_body_export.x3dv");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where.line, 5u) << r.error().to_string();
    EXPECT_NE(r.error().message.find("EXPORT"), std::string::npos);
}

}  // namespace

namespace {

bool has_warning(const Diagnostics& d, const std::string& word) {
    for (const Diagnostic& x : d)
        if (x.kind == Diagnostic::Kind::Warning && x.message.find(word) != std::string::npos)
            return true;
    return false;
}

TEST(X3dGeometry, CoordinateDefinedInAKeptLineSetIsUsedByTheFaceSet) {
    // FreeCAD (kicad-3d-models-in-freecad/assieme_leg-fc.wrl: 50 IndexedFaceSets) DEFs the
    // Coordinate in an IndexedLineSet and USEs it in the IndexedFaceSet that follows.
    const auto r = read_text(
        vrml("Shape { geometry IndexedLineSet { coord DEF o1 Coordinate { point [ 0 0 0, 1 0 0, "
             "0 1 0, 0 0 1 ] } coordIndex [ 0 1 -1 ] } }\n"
             "Shape { geometry IndexedFaceSet { coord USE o1 coordIndex [ 0 1 2 -1 0 2 3 -1 ] } }"),
        "freecad.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_EQ(r->scene.shapes[0].mesh.face_count(), 2u);
    EXPECT_EQ(r->scene.shapes[0].mesh.positions.size(), 4u);
    // Written back, the kept line set keeps DEF o1 and the face set does not define it again.
    for (const Format f : {Format::Vrml, Format::X3dv}) {
        const auto text = encode(r->scene, f);
        ASSERT_TRUE(text);
        const std::size_t first = text->find("DEF o1 ");
        ASSERT_NE(first, std::string::npos) << *text;
        EXPECT_EQ(text->find("DEF o1 ", first + 1), std::string::npos) << *text;
        ASSERT_TRUE(read_text(*text, "again" + extension(f)));
    }
}

TEST(X3dGeometry, GeometryLeftInKeptTextIsNamedInAWarning) {
    const std::string ifs =
        "IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 "
        "-1 ] }";
    const auto proto =
        read_text(vrml("PROTO Tri [ ] { Shape { geometry " + ifs + " } }\nTri { }"), "proto.wrl");
    ASSERT_TRUE(proto) << proto.error().to_string();
    // A face set literal in a classic PROTO body is refined there (proto_refine_test.cpp);
    // one the reader cannot take (IS inside) is named.
    EXPECT_EQ(proto->scene.shapes.size(), 1u);
    EXPECT_FALSE(has_warning(proto->diagnostics, "PROTO Tri"));
    std::string is_ifs = ifs;
    is_ifs.replace(is_ifs.find("[ 0 1 2 -1 ]"), 12, "IS i");
    const auto kept =
        read_text(vrml("PROTO Tri [ field MFInt32 i [ 0 1 2 -1 ] ] { Shape { geometry " + is_ifs +
                       " } }\nTri { }"),
                  "proto.wrl");
    ASSERT_TRUE(kept) << kept.error().to_string();
    EXPECT_TRUE(has_warning(kept->diagnostics,
                            "1 geometry node (IndexedFaceSet or triangle sets) inside 1x PROTO Tri "
                            "is kept as written"));
    const auto xml = read_text(
        "<X3D profile='Immersive' version='3.3'><Scene><ProtoDeclare name='P'><ProtoBody>"
        "<Shape><IndexedTriangleSet index='0 1 2'><Coordinate point='0 0 0 1 0 0 0 1 0'/>"
        "</IndexedTriangleSet></Shape></ProtoBody></ProtoDeclare></Scene></X3D>",
        "proto.x3d");
    ASSERT_TRUE(xml) << xml.error().to_string();
    EXPECT_TRUE(has_warning(
        xml->diagnostics,
        "1 geometry node (IndexedFaceSet or triangle sets) inside 1x PROTO P is kept as written"));
}

}  // namespace

namespace {

TEST(X3dHAnim, SegmentShapesAreRefinedAndTheSkinIsKeptWithAWarning) {
    const std::string ifs =
        "IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0, 0 0 1 ] } coordIndex "
        "[ 0 1 2 -1 0 2 3 -1 0 3 1 -1 1 3 2 -1 ] }";
    const std::string classic = x3dv(
        "COMPONENT H-Anim:1\n"
        "DEF H HAnimHumanoid { name \"h\" version \"2.0\"\n"
        "  skeleton [ DEF J HAnimJoint { name \"humanoid_root\" center 0 1 0 children [\n"
        "    DEF S HAnimSegment { name \"sacrum\" children [ Shape { geometry " +
        ifs +
        " } ] } ] } ]\n"
        "  joints [ USE J ] segments [ USE S ]\n"
        "  skinCoord DEF SC Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n"
        "  skin [ Shape { geometry IndexedFaceSet { coord USE SC coordIndex [ 0 1 2 -1 ] } } ] }");
    const std::string xml =
        "<X3D profile='Full' version='4.0'><Scene>"
        "<HAnimHumanoid DEF='H' name='h' version='2.0'>"
        "<HAnimJoint DEF='J' name='humanoid_root' center='0 1 0' containerField='skeleton'>"
        "<HAnimSegment DEF='S' name='sacrum'><Shape><IndexedFaceSet coordIndex='0 1 2 -1 0 2 3 -1 "
        "0 3 1 -1 1 3 2 -1'><Coordinate point='0 0 0 1 0 0 0 1 0 0 0 1'/></IndexedFaceSet>"
        "</Shape></HAnimSegment></HAnimJoint>"
        "<HAnimJoint USE='J' containerField='joints'/><HAnimSegment USE='S' "
        "containerField='segments'/>"
        "<Shape containerField='skin'><IndexedFaceSet coordIndex='0 1 2 -1'><Coordinate "
        "point='0 0 0 1 0 0 0 1 0'/></IndexedFaceSet></Shape>"
        "</HAnimHumanoid></Scene></X3D>";
    for (const auto& [text, name] :
         {std::pair{classic, std::string("h.x3dv")}, std::pair{xml, std::string("h.x3d")}}) {
        const auto r = read_text(text, name);
        ASSERT_TRUE(r) << name << ": " << r.error().to_string();
        ASSERT_EQ(r->scene.shapes.size(), 1u) << name;  // the segment's Shape, not the skin
        EXPECT_EQ(r->scene.shapes[0].mesh.face_count(), 4u);
        EXPECT_TRUE(has_warning(r->diagnostics, "in the skin of 1x HAnimHumanoid")) << name;
        const Format f = name.ends_with(".x3d") ? Format::X3d : Format::X3dv;
        const auto out = encode(r->scene, f);
        ASSERT_TRUE(out);
        // The joints list follows the skeleton that DEFs its joints.
        const std::size_t def = out->find(f == Format::X3d ? "DEF='J'" : "DEF J ");
        const std::size_t use = out->find(f == Format::X3d ? "USE=\"J\"" : "USE J");
        ASSERT_NE(def, std::string::npos) << *out;
        ASSERT_NE(use, std::string::npos) << *out;
        EXPECT_LT(def, use) << *out;
        EXPECT_NE(out->find("HAnimSegment"), std::string::npos) << *out;
        if (f == Format::X3d) {
            EXPECT_NE(out->find("containerField='skeleton'"), std::string::npos);
        }
        const auto again = read_text(*out, "again" + extension(f));
        ASSERT_TRUE(again) << again.error().to_string() << "\n" << *out;
        EXPECT_EQ(again->scene.shapes.size(), 1u);
        if (have_program("tovrmlx3d")) {
            const meshpost::test::TempDir tmp;
            const fs::path file = tmp.path / ("h" + extension(f));
            std::ofstream(file, std::ios::binary) << *out;
            EXPECT_EQ(tovrmlx3d_stderr(file), "") << *out;
        }
    }
}

}  // namespace

namespace {

TEST(X3dGeometry, QuadSetsAreReadAsQuadFaces) {
    // xj3d quadset.x3dv and x3d-resources IndexedQuadSetExample.x3d were kept unrefined.
    const auto q = read_text(x3dv("Shape { geometry QuadSet { coord Coordinate { point [ 0 0 0, "
                                  "1 0 0, 1 1 0, 0 1 0, 0 0 1, 1 0 1, 1 1 1, 0 1 1 ] } } }"),
                             "q.x3dv");
    ASSERT_TRUE(q) << q.error().to_string();
    ASSERT_EQ(q->scene.shapes.size(), 1u);
    EXPECT_EQ(q->scene.shapes[0].mesh.face_count(), 4u);  // two quads, two triangles each
    const auto iq = read_text(
        "<X3D profile='Interchange' version='3.3'><Scene><Shape><IndexedQuadSet "
        "index='0 1 2 3 4 5 6 7 9'><Coordinate point='0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 "
        "0 1 1'/></IndexedQuadSet></Shape></Scene></X3D>",
        "iq.x3d");
    ASSERT_TRUE(iq) << iq.error().to_string();
    ASSERT_EQ(iq->scene.shapes.size(), 1u);
    EXPECT_EQ(iq->scene.shapes[0].mesh.face_count(), 4u);
    bool trailing = false;  // the ninth index is said to be ignored
    for (const Diagnostic& d : iq->diagnostics)
        trailing |= d.message.find("trailing value") != std::string::npos;
    EXPECT_TRUE(trailing);
}

}  // namespace

namespace {

TEST(X3dDefUse, AUseWhoseDefIsNotWrittenBecomesTheDef) {
    // Titania DEFs nodes inside metadata; meshpost does not write a grouping node's
    // metadata, so the first USE must carry the node ("Incorrect USE clause" otherwise).
    const auto r =
        read_text(x3dv("Transform { metadata MetadataSet { name \"m\" value [ DEF VP Viewpoint { "
                       "description \"kept\" } ] } children [ " +
                       std::string(kTriangle) + " ] }\nUSE VP\nUSE VP\n"),
                  "titania.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    const auto text = encode(r->scene, Format::X3dv);
    ASSERT_TRUE(text);
    const std::size_t def = text->find("DEF VP Viewpoint");
    ASSERT_NE(def, std::string::npos) << *text;
    const std::size_t use = text->find("USE VP");
    ASSERT_NE(use, std::string::npos) << *text;
    EXPECT_LT(def, use) << *text;
    EXPECT_EQ(text->find("DEF VP", def + 1), std::string::npos) << *text;  // once
    if (have_program("tovrmlx3d")) {
        const meshpost::test::TempDir tmp;
        const fs::path file = tmp.path / "t.x3dv";
        std::ofstream(file, std::ios::binary) << *text;
        EXPECT_EQ(tovrmlx3d_stderr(file), "") << *text;
    }
    // Where the DEF is written (a kept WorldInfo), the USEs stay USEs.
    const auto kept = read_text(
        x3dv("WorldInfo { metadata MetadataSet { value [ DEF VP Viewpoint { } ] } }\nUSE VP\n"),
        "worldinfo.x3dv");
    ASSERT_TRUE(kept) << kept.error().to_string();
    const auto text2 = encode(kept->scene, Format::X3dv);
    ASSERT_TRUE(text2);
    EXPECT_EQ(text2->find("DEF VP", text2->find("DEF VP") + 1), std::string::npos) << *text2;
    EXPECT_NE(text2->find("USE VP"), std::string::npos) << *text2;
}

}  // namespace

namespace {

TEST(X3dHAnim, AProtoNamedLikeAnHAnimNodeStaysAProtoInstance) {
    // xj3d DiamondManLOA-0.wrl (X3dToVrml97 output) declares PROTO HAnimHumanoid etc.
    const auto r = read_text(vrml("PROTO HAnimJoint [ exposedField MFNode children [ ] ] "
                                  "{ Transform { children IS children } }\n"
                                  "HAnimJoint { children [ " +
                                  std::string(kTriangle) + " ] }"),
                             "diamond.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    // The face set given in the instance's children is refined there, in the instance.
    EXPECT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_FALSE(has_warning(r->diagnostics, "PROTO instance HAnimJoint"));
    EXPECT_TRUE(r->scene.nodes[r->scene.roots.back()].verbatim.has_value());
    const auto text = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("HAnimJoint { children ["), std::string::npos) << *text;
}

}  // namespace

namespace {

TEST(X3dDefUse, Vrml97OutputDropsX3dMetadataWithOneLoss) {
    const auto r = read_text(
        x3dv("Viewpoint { description \"v\" metadata DEF M MetadataString { value [ \"b\" ] } }\n"
             "NavigationInfo { metadata USE M }\nMetadataString { value [ \"top\" ] }\n" +
             std::string(kTriangle)),
        "meta.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    Diagnostics d;
    const auto text = encode(r->scene, Format::Vrml, &d);
    ASSERT_TRUE(text);
    EXPECT_EQ(text->find("etadata"), std::string::npos) << *text;
    EXPECT_NE(text->find("Viewpoint { description \"v\""), std::string::npos) << *text;
    std::size_t losses = 0;
    for (const Diagnostic& x : d)
        losses += x.kind == Diagnostic::Kind::Loss &&
                  x.message.find("3 X3D nodes") != std::string::npos &&
                  x.message.find("Viewpoint.metadata (1)") != std::string::npos &&
                  x.message.find("MetadataString (1)") != std::string::npos;
    EXPECT_EQ(losses, 1u);
    // X3D outputs keep them.
    const auto x3d = encode(r->scene, Format::X3dv);
    ASSERT_TRUE(x3d);
    EXPECT_NE(x3d->find("metadata DEF M MetadataString"), std::string::npos) << *x3d;
}

}  // namespace

// Castle Game Engine's Appearance.effects (castle-model-viewer's water example) was an
// error, "unknown field 'effects' in Appearance", so the file was not read at all. It is
// skipped like Appearance.shaders, with a loss naming it, and the shape is refined.
TEST(X3dGrammar, CastleAppearanceEffectsIsSkippedWithALoss) {
    constexpr std::string_view kEffects = R"(#X3D V3.2 utf8
PROFILE Interchange
Shape {
  appearance Appearance {
    material Material { }
    effects DEF E Effect { language "GLSL" parts [ EffectPart { type "VERTEX" url "a.vs" } ] }
  }
  geometry IndexedFaceSet {
    coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }
    coordIndex [ 0 1 2 3 -1 ]
  }
}
)";
    const auto r = read_text(kEffects, "effects.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.size(), 1u);
    bool named = false;
    for (const Diagnostic& d : r->diagnostics)
        named = named || (d.kind == Diagnostic::Kind::Loss &&
                          d.message.find("Appearance effects is not carried") != std::string::npos);
    EXPECT_TRUE(named);
}
