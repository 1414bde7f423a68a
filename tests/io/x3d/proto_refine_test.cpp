// SPDX-License-Identifier: Apache-2.0
// PROTO refinement (issue 20): an IndexedFaceSet written literally in a PROTO body is
// refined once, in the body (every instance shares it); one given literally in an
// instance's field value (an SFNode field) is refined there; the declarations and
// instances are kept and written in the input's classic encoding. Faces are counted in
// and out, the output is read again, and tovrmlx3d reads it with no warning.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/refine.h"
#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

// A body face set (2 triangles), two instances of it, and an instance of a PROTO whose
// SFNode field holds a face set (1 quad = 2 triangles).
const char* kProtos =
    "#VRML V2.0 utf8\n"
    "PROTO Tile [ field SFColor c 1 0 0 ] {\n"
    "  Shape {\n"
    "    appearance Appearance { material Material { diffuseColor IS c } }\n"
    "    geometry IndexedFaceSet {\n"
    "      coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }\n"
    "      coordIndex [ 0 1 2 -1 0 2 3 -1 ]\n"
    "    }\n"
    "  }\n"
    "}\n"
    "PROTO Holder [ field SFNode g NULL ] { Shape { geometry IS g } }\n"
    "Tile { c 0 1 0 }\n"
    "Transform { translation 3 0 0 children Tile { } }\n"
    "Holder { g IndexedFaceSet {\n"
    "  coord Coordinate { point [ 0 0 1, 1 0 1, 1 1 1, 0 1 1 ] }\n"
    "  coordIndex [ 0 1 2 3 -1 ] } }\n";

std::size_t count(const std::string& s, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t k = s.find(what); k != std::string::npos; k = s.find(what, k + 1)) ++n;
    return n;
}

Result<SceneRefined> refine_once(const Scene& scene) {
    return refine(scene, meshpost::test::refine_options(1, true));
}

bool warns_about(const Diagnostics& d, const std::string& what) {
    for (const Diagnostic& x : d)
        if (x.kind != Diagnostic::Kind::Note && x.message.find(what) != std::string::npos)
            return true;
    return false;
}

TEST(X3dProtoRefine, BodyAndInstanceFaceSetsAreReadAsShapes) {
    const Decoded r = parsed(kProtos, "protos.wrl");
    ASSERT_EQ(r.scene.shapes.size(), 2u);
    EXPECT_EQ(r.scene.face_count(), 4u);
    // Nothing is reported as kept unrefined any more.
    EXPECT_FALSE(warns_about(r.diagnostics, "not refined")) << r.diagnostics.size();
    for (const Diagnostic& d : r.diagnostics)
        EXPECT_EQ(d.message.find("geometry"), std::string::npos) << d.message;
}

TEST(X3dProtoRefine, RefinedInPlaceAndKeptInEveryClassicEncoding) {
    const Decoded r = parsed(kProtos, "protos.wrl");
    const auto refined = refine_once(r.scene);
    ASSERT_TRUE(refined) << refined.error().to_string();
    EXPECT_EQ(refined->scene.face_count(), 16u);  // 4 triangles, each split in 4
    for (const Format f : {Format::Vrml, Format::X3dv}) {
        const auto text = encode(refined->scene, f);
        ASSERT_TRUE(text) << text.error().to_string();
        // The declarations and the three instances are kept, with the PROTO's own name.
        EXPECT_EQ(count(*text, "PROTO Tile"), 1u) << *text;
        EXPECT_EQ(count(*text, "PROTO Holder"), 1u) << *text;
        EXPECT_EQ(count(*text, "Tile {"), 2u) << *text;
        EXPECT_EQ(count(*text, "Holder {"), 1u) << *text;
        EXPECT_EQ(count(*text, "diffuseColor IS c"), 1u) << *text;
        EXPECT_EQ(count(*text, "geometry IS g"), 1u) << *text;
        // Read again: the body and the instance hold the refined face sets.
        const auto again = read_text(*text, "again" + extension(f));
        ASSERT_TRUE(again) << again.error().to_string() << "\n" << *text;
        ASSERT_EQ(again->scene.shapes.size(), 2u) << *text;
        EXPECT_EQ(again->scene.face_count(), 16u) << *text;
        for (std::size_t s = 0; s < 2; ++s)
            EXPECT_EQ(again->scene.shapes[s].mesh.positions,
                      refined->scene.shapes[s].mesh.positions)
                << s;
        if (have_program("tovrmlx3d")) {
            const meshpost::test::TempDir tmp;
            const fs::path file = tmp.path / ("protos" + extension(f));
            std::ofstream(file, std::ios::binary) << *text;
            EXPECT_EQ(tovrmlx3d_stderr(file), "") << *text;
        }
    }
}

TEST(X3dProtoRefine, UnrefinedOutputIsTheSameGraph) {
    // Written without refinement and read again, the same shapes come back (the face sets
    // are put back where they were).
    const Decoded r = parsed(kProtos, "protos.wrl");
    const auto text = encode(r.scene, Format::Vrml);
    ASSERT_TRUE(text);
    const Decoded again = parsed(*text, "again.wrl");
    expect_same_shapes(r.scene, again.scene, "protos");
}

TEST(X3dProtoRefine, FaceSetsWithIsOrDefInsideStayAsWrittenWithAWarning) {
    // coordIndex IS-connected: the data lives in each instance, not in the body; a DEF
    // inside the face set names a node of the PROTO's own scope. Both are kept.
    const char* text =
        "#VRML V2.0 utf8\n"
        "PROTO Mesh [ field MFInt32 idx [ 0 1 2 -1 ] ] {\n"
        "  Shape { geometry IndexedFaceSet {\n"
        "    coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0 ] } coordIndex IS idx } }\n"
        "}\n"
        "PROTO Named [ ] {\n"
        "  Shape { geometry IndexedFaceSet {\n"
        "    coord DEF P Coordinate { point [ 0 0 0, 1 0 0, 1 1 0 ] } coordIndex [ 0 1 2 -1 ] } }\n"
        "}\n"
        "Mesh { }\n"
        "Named { }\n";
    const Decoded r = parsed(text, "kept.wrl");
    EXPECT_EQ(r.scene.shapes.size(), 0u);
    EXPECT_TRUE(warns_about(r.diagnostics, "PROTO Mesh")) << r.diagnostics.size();
    EXPECT_TRUE(warns_about(r.diagnostics, "PROTO Named")) << r.diagnostics.size();
    const auto out = encode(r.scene, Format::Vrml);
    ASSERT_TRUE(out);
    EXPECT_NE(out->find("coordIndex IS idx"), std::string::npos) << *out;
    EXPECT_NE(out->find("coord DEF P Coordinate"), std::string::npos) << *out;
}

TEST(X3dProtoRefine, AnX3dTriangleSetInABodyIsWrittenBackAsAnIndexedFaceSet) {
    const char* text =
        "#X3D V3.3 utf8\nPROFILE Immersive\n"
        "PROTO Tri [ ] { Shape { geometry IndexedTriangleSet { index [ 0 1 2 ]\n"
        "  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0 ] } } } }\n"
        "Tri { }\n";
    const Decoded r = parsed(text, "tri.x3dv");
    ASSERT_EQ(r.scene.shapes.size(), 1u);
    const auto refined = refine_once(r.scene);
    ASSERT_TRUE(refined) << refined.error().to_string();
    EXPECT_EQ(refined->scene.face_count(), 4u);
    const auto out = encode(refined->scene, Format::X3dv);
    ASSERT_TRUE(out);
    EXPECT_EQ(out->find("IndexedTriangleSet"), std::string::npos) << *out;
    const auto again = read_text(*out, "again.x3dv");
    ASSERT_TRUE(again) << again.error().to_string() << *out;
    EXPECT_EQ(again->scene.face_count(), 4u) << *out;
}

TEST(X3dProtoRefine, ExternProtoIsNotFetched) {
    const char* text =
        "#VRML V2.0 utf8\n"
        "EXTERNPROTO Far [ field SFNode g ] \"far.wrl#Far\"\n"
        "Far { g IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0 ] }\n"
        "  coordIndex [ 0 1 2 -1 ] } }\n";
    const Decoded r = parsed(text, "extern.wrl");
    // The instance's own face set is refined; the declaration is kept with a note.
    EXPECT_EQ(r.scene.shapes.size(), 1u);
    bool noted = false;
    for (const Diagnostic& d : r.diagnostics)
        noted = noted || d.message.find("url not fetched") != std::string::npos;
    EXPECT_TRUE(noted);
    const auto out = encode(r.scene, Format::Vrml);
    ASSERT_TRUE(out);
    EXPECT_NE(out->find("EXTERNPROTO Far"), std::string::npos) << *out;
    EXPECT_NE(out->find("\"far.wrl#Far\""), std::string::npos) << *out;
}

}  // namespace

TEST(X3dProtoRefine, OtherFormatsLeaveProtoShapesOutWithALoss) {
    // PROTO instances are not expanded, so a body's face set has no place in a glTF or
    // single-mesh output: it is left out (not written once at the declaration), and a
    // loss says so.
    const Decoded r = parsed(kProtos, "protos.wrl");
    Diagnostics losses;
    const auto flat = flatten(r.scene, {}, &losses);
    ASSERT_TRUE(flat) << flat.error().to_string();
    EXPECT_EQ(flat->face_count(), 0u);
    EXPECT_TRUE(warns_about(losses, "inside PROTO text"));

    // glTF output of these shapes alone has nothing to write: an error naming them
    // (issue 25: it wrote an empty GLB with exit 0), as the single-mesh writers give.
    WriteOptions o;
    o.format = Format::Glb;
    Diagnostics d;
    const auto glb = encode_scene(r.scene, o, d);
    ASSERT_FALSE(glb);
    EXPECT_EQ(glb.error().code, ErrorCode::Unsupported);
    EXPECT_NE(glb.error().message.find("nothing to write as GLB: no meshes; the scene has 2 "
                                       "shapes inside PROTO text"),
              std::string::npos)
        << glb.error().message;
}
