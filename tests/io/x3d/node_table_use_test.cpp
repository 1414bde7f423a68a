// SPDX-License-Identifier: Apache-2.0
// What the node table is used for (issue 20): field types of kept nodes converted between
// the classic and XML encodings, containerField written only where it is not the default,
// and VRML97 output without X3D-only nodes and fields (one loss naming them), renamed fields
// mapped. tovrmlx3d (view3dscene) re-reads the VRML97 outputs where it is installed.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "io/x3d/vrml_passthrough.h"
#include "io_helpers.h"
#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

std::string x3dv(const std::string& body) {
    return "#X3D V3.3 utf8\nPROFILE Immersive\n" + body + "\n";
}

const char* kTriangle =
    "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } "
    "coordIndex [ 0 1 2 -1 ] } }";

std::size_t losses_with(const Diagnostics& d, const std::string& text) {
    std::size_t n = 0;
    for (const Diagnostic& x : d)
        n += x.kind == Diagnostic::Kind::Loss && x.message.find(text) != std::string::npos;
    return n;
}

std::size_t losses(const Diagnostics& d) {
    std::size_t n = 0;
    for (const Diagnostic& x : d) n += x.kind == Diagnostic::Kind::Loss;
    return n;
}

void expect_tovrmlx3d_reads(const std::string& text, const char* name) {
    if (!have_program("tovrmlx3d")) return;
    const meshpost::test::TempDir tmp;
    const fs::path file = tmp.path / name;
    std::ofstream(file, std::ios::binary) << text;
    EXPECT_EQ(tovrmlx3d_stderr(file), "") << text;
}

TEST(X3dFieldTypes, MfStringOfAnUnlistedFieldKeepsItsQuotesInXml) {
    // MetadataString.value is MFString: an unbracketed single string is one element, which
    // XML writes quoted. The value's form alone said SFString (value='a').
    const auto x = detail::classic_to_xml("MetadataString { name \"n\" value \"a b\" }");
    ASSERT_TRUE(x);
    EXPECT_NE(x->find("value='&quot;a b&quot;'"), std::string::npos) << *x;
    EXPECT_NE(x->find("name='n'"), std::string::npos) << *x;  // SFString: no quotes
}

TEST(X3dFieldTypes, XmlValuesBecomeClassicByTheirTableType) {
    // MFString and MFFloat of fields the old lists did not have; a single-element MFFloat
    // must be bracketed, an MFString list of two must stay two strings.
    const auto s = detail::xml_to_classic(
        "<MetadataSet name='s'><MetadataString value='\"a\" \"b\"' containerField='value'/>"
        "<MetadataFloat value='1.5' containerField='value'/></MetadataSet>",
        false);
    ASSERT_TRUE(s);
    EXPECT_NE(s->find("MetadataString { value [ \"a\" \"b\" ] }"), std::string::npos) << *s;
    EXPECT_NE(s->find("MetadataFloat { value [ 1.5 ] }"), std::string::npos) << *s;
    EXPECT_NE(s->find("name \"s\""), std::string::npos) << *s;
    // SFBool / MFBool and a malformed number of a typed field (not converted at all).
    const auto b = detail::xml_to_classic("<Viewpoint jump='false' description='v'/>", false);
    ASSERT_TRUE(b);
    EXPECT_NE(b->find("jump FALSE"), std::string::npos) << *b;
    EXPECT_FALSE(detail::xml_to_classic("<Viewpoint position='1 x 3'/>", false));
    // An unknown node keeps the inferred types.
    const auto u = detail::xml_to_classic("<CoVendorNode size='1 2 3' label='x'/>", false);
    ASSERT_TRUE(u);
    EXPECT_NE(u->find("size 1 2 3"), std::string::npos) << *u;
    EXPECT_NE(u->find("label \"x\""), std::string::npos) << *u;
}

TEST(X3dFieldTypes, ContainerFieldIsWrittenOnlyWhereItIsNotTheDefault) {
    const auto x = detail::classic_to_xml(
        "Collision { proxy Box { } metadata MetadataSet { value [ MetadataInteger { } ] } "
        "children [ Shape { geometry Sphere { } } ] }");
    ASSERT_TRUE(x);
    EXPECT_NE(x->find("<Box containerField='proxy'"), std::string::npos) << *x;  // geometry
    EXPECT_NE(x->find("<MetadataInteger containerField='value'"), std::string::npos) << *x;
    // Metadata nodes always say it: the default is metadata in X3D 3.x, value in 4.0.
    EXPECT_NE(x->find("<MetadataSet containerField='metadata'>"), std::string::npos) << *x;
    EXPECT_NE(x->find("<Shape>"), std::string::npos) << *x;
    EXPECT_NE(x->find("<Sphere/>"), std::string::npos) << *x;
    EXPECT_EQ(x->find("containerField='children'"), std::string::npos) << *x;
    // And back: the defaults place the children in their fields.
    const auto c = detail::xml_to_classic(*x, false);
    ASSERT_TRUE(c);
    EXPECT_NE(c->find("proxy Box"), std::string::npos) << *c;
    EXPECT_NE(c->find("metadata MetadataSet"), std::string::npos) << *c;
    EXPECT_NE(c->find("value [ MetadataInteger"), std::string::npos) << *c;
}

TEST(X3dVrml97, X3dOnlyNodesAndFieldsAreDroppedWithOneLossNamingThem) {
    const auto r = read_text(
        x3dv("DEF VP Viewpoint { description \"v\" centerOfRotation 1 2 3 position 0 0 10 }\n"
             "DEF O OrthoViewpoint { description \"o\" }\n"
             "Viewpoint { description \"w\" retainUserOffsets TRUE }\n"
             "DEF T TimeSensor { }\n"
             "ROUTE T.isActive TO O.set_bind\n"
             "ROUTE T.isActive TO VP.set_bind\n" +
             std::string(kTriangle)),
        "x3donly.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    Diagnostics d;
    const auto text = encode(r->scene, Format::Vrml, &d);
    ASSERT_TRUE(text);
    EXPECT_EQ(text->find("centerOfRotation"), std::string::npos) << *text;
    EXPECT_EQ(text->find("OrthoViewpoint"), std::string::npos) << *text;
    EXPECT_EQ(text->find("retainUserOffsets"), std::string::npos) << *text;
    EXPECT_EQ(text->find("TO O.set_bind"), std::string::npos) << *text;
    EXPECT_NE(text->find("TO VP.set_bind"), std::string::npos) << *text;
    EXPECT_NE(text->find("position 0 0 10"), std::string::npos) << *text;
    EXPECT_EQ(losses_with(d, "have no VRML97 form"), 1u);
    EXPECT_EQ(losses_with(d, "Viewpoint.centerOfRotation (1)"), 1u);
    EXPECT_EQ(losses_with(d, "Viewpoint.retainUserOffsets (1)"), 1u);
    EXPECT_EQ(losses_with(d, "OrthoViewpoint (1)"), 1u);
    EXPECT_EQ(losses_with(d, "ROUTE OrthoViewpoint.set_bind (1)"), 1u);
    EXPECT_EQ(losses_with(d, "4 X3D nodes, fields and ROUTEs"), 1u);
    EXPECT_EQ(losses(d), 1u);
    expect_tovrmlx3d_reads(*text, "x3donly.wrl");
    // The X3D outputs keep it all.
    const auto x = encode(r->scene, Format::X3dv);
    ASSERT_TRUE(x);
    EXPECT_NE(x->find("centerOfRotation 1 2 3"), std::string::npos) << *x;
    EXPECT_NE(x->find("OrthoViewpoint"), std::string::npos) << *x;
}

TEST(X3dVrml97, XmlKeptNodesLoseTheirX3dFieldsAndRenamedFieldsGetVrml97Names) {
    const auto r = read_text(
        "<?xml version='1.0'?><X3D profile='Immersive' version='3.3'><Scene>"
        "<Viewpoint description='v' centerOfRotation='1 2 3'/>"
        "<Collision enabled='false'><Shape><Box/></Shape></Collision>"
        "<Shape><IndexedFaceSet coordIndex='0 1 2 -1'><Coordinate point='0 0 0 1 0 0 0 1 0'/>"
        "</IndexedFaceSet></Shape></Scene></X3D>",
        "kept.x3d");
    ASSERT_TRUE(r) << r.error().to_string();
    Diagnostics d;
    const auto text = encode(r->scene, Format::Vrml, &d);
    ASSERT_TRUE(text);
    EXPECT_EQ(text->find("centerOfRotation"), std::string::npos) << *text;
    EXPECT_NE(text->find("description \"v\""), std::string::npos) << *text;
    EXPECT_NE(text->find("collide FALSE"), std::string::npos) << *text;
    EXPECT_EQ(text->find("enabled"), std::string::npos) << *text;
    EXPECT_EQ(losses_with(d, "Viewpoint.centerOfRotation (1)"), 1u);
    expect_tovrmlx3d_reads(*text, "kept.wrl");
}

TEST(X3dVrml97, ProtoInstancesAndScriptInterfacesAreNotJudgedByTheTable) {
    // A PROTO named like an X3D node (xj3d DiamondManLOA: PROTO HAnimJoint) is not dropped,
    // nor are a Script's own fields.
    const std::string text =
        "PROTO HAnimJoint [ exposedField MFNode children [ ] exposedField SFString name \"\" ] "
        "{ Transform { children IS children } }\n"
        "HAnimJoint { name \"j\" children [ ] }\n"
        "Script { eventIn SFBool go field SFNode keep NULL url \"javascript:function go(v){}\" }";
    detail::Vrml97Filter f;
    detail::note_protos(text, f);
    const std::string out = detail::vrml97_filter(text, f);
    EXPECT_EQ(out, text);
    EXPECT_EQ(f.summary(), "");
    // LOD/Switch children of kept X3D classic text get VRML97's field names.
    detail::Vrml97Filter g;
    const std::string lod = detail::vrml97_filter(
        "LOD { range [ 10 ] children [ Group { } Group { } ] metadata MetadataString { } }", g);
    EXPECT_EQ(lod, "LOD { range [ 10 ] level [ Group { } Group { } ]  }");
    EXPECT_EQ(g.renamed, 1u);
    EXPECT_EQ(g.summary(),
              "1 X3D node, field or ROUTE has no VRML97 form; dropped: "
              "LOD.metadata (1)");
    // Text that does not parse is kept as it is, and counts nothing.
    detail::Vrml97Filter h;
    EXPECT_EQ(detail::vrml97_filter("Viewpoint { centerOfRotation 1 2 3 ", h),
              "Viewpoint { centerOfRotation 1 2 3 ");
    EXPECT_EQ(h.summary(), "");
}

TEST(X3dVrml97, ADefInsideADroppedNodeTakesItsUsesAlong) {
    detail::Vrml97Filter f;
    const std::string a = detail::vrml97_filter("DEF L Layer { children [ DEF G Group { } ] }",
                                                f);  // Layering: X3D 3.2
    const std::string b = detail::vrml97_filter("Transform { children [ USE G USE L ] }", f);
    EXPECT_EQ(a, "");
    EXPECT_EQ(b, "Transform { children [   ] }");
    EXPECT_NE(f.summary().find("Layer (1)"), std::string::npos) << f.summary();
    EXPECT_NE(f.summary().find("USE Group (1)"), std::string::npos) << f.summary();
}

TEST(X3dFieldTypes, KeptNodesRoundTripClassicXmlClassic) {
    // classic -> XML -> classic -> XML: the second XML is the first (the conversion is
    // a fixpoint after one round), for nodes whose fields span the table's types.
    const char* nodes[] = {
        "DEF V Viewpoint { description \"a \\\"q\\\" b\" position 0 1 10 orientation 0 1 0 "
        "0.5 fieldOfView 0.7 jump FALSE centerOfRotation 1 2 3 }",
        "NavigationInfo { type [ \"EXAMINE\" \"ANY\" ] avatarSize [ 0.25 1.6 0.75 ] headlight "
        "TRUE speed 2 }",
        "Background { skyColor [ 0 0 1, 0 1 0 ] skyAngle [ 1.2 ] groundColor 0.5 0.5 0.5 frontUrl "
        "\"f.png\" }",
        "DEF T TimeSensor { cycleInterval 4 loop TRUE startTime 0 }",
        "PositionInterpolator { key [ 0 0.5 1 ] keyValue [ 0 0 0, 1 1 1, 2 2 2 ] }",
        "Collision { collide FALSE proxy Box { size 1 2 3 } children [ Group { } ] }",
        "MetadataSet { name \"m\" value [ MetadataString { value \"one\" } MetadataFloat { value "
        "2.5 } MetadataInteger { value [ 1 2 3 ] } ] }",
        "Fog { color 1 1 1 fogType \"EXPONENTIAL\" visibilityRange 30 }",
        "Sound { source AudioClip { url \"a.wav\" loop TRUE } maxFront 20 spatialize FALSE }",
        "Extrusion { crossSection [ 0 0, 1 0, 1 1, 0 0 ] spine [ 0 0 0, 0 1 0 ] scale [ 1 1 ] "
        "solid FALSE }",
        "Switch { whichChoice 1 choice [ Shape { geometry Sphere { radius 2 } } Shape { geometry "
        "Cone { } } ] }",
    };
    for (const char* text : nodes) {
        const auto x1 = detail::classic_to_xml(text);
        ASSERT_TRUE(x1) << text;
        const auto c1 = detail::xml_to_classic(*x1, false);
        ASSERT_TRUE(c1) << *x1;
        const auto x2 = detail::classic_to_xml(*c1);
        ASSERT_TRUE(x2) << *c1;
        EXPECT_EQ(*x2, *x1) << text << "\n" << *c1;
        const auto c2 = detail::xml_to_classic(*x2, false);
        ASSERT_TRUE(c2) << *x2;
        EXPECT_EQ(*c2, *c1) << text;
    }
}

}  // namespace
