// SPDX-License-Identifier: Apache-2.0
// VRML97 / X3D classic: tokenizer, parser, writer, round trips, external check.
#include <gtest/gtest.h>
#include <unistd.h>

#include <clocale>
#include <cmath>
#include <random>

#include "io/x3d/vrml_tokenizer.h"
#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

const char* kHeader = "#VRML V2.0 utf8\n";

struct Tok {
    detail::ReadContext ctx{"t.wrl", {}, nullptr, nullptr};
};

std::vector<detail::Token> tokens(std::string_view text, Status* status = nullptr) {
    const static Tok t;
    detail::Tokenizer tok(text, t.ctx);
    std::vector<detail::Token> out;
    for (;;) {
        const Status s = tok.advance();
        if (!s) {
            if (status) *status = s;
            return out;
        }
        if (tok.current().kind == detail::TokenKind::End) break;
        out.push_back(tok.current());
    }
    if (status) *status = Ok{};
    return out;
}

detail::NumberError int_of(std::string_view s, std::int32_t& v) {
    return detail::parse_int32(s, v);
}

const Node* find_node(const Scene& s, std::string_view kind, std::string_view name = {}) {
    for (const Node& n : s.nodes)
        if (type_name(n) == kind && (name.empty() || n.name == name)) return &n;
    return nullptr;
}

// The Body shape of wrl/all_fields.wrl and x3d/all_fields.x3d.
void expect_all_fields_body(const Scene& scene) {
    ASSERT_EQ(scene.shapes.size(), 1u);
    const Shape& s = scene.shapes[0];
    EXPECT_EQ(s.name, "Body");
    EXPECT_EQ(s.coord_name, "Pts");
    EXPECT_EQ(s.source_node, "IndexedFaceSet");
    EXPECT_FALSE(s.solid);
    ASSERT_TRUE(s.crease_angle.has_value());
    EXPECT_FLOAT_EQ(*s.crease_angle, 0.5f);
    const Mesh& m = s.mesh;
    ASSERT_EQ(m.positions.size(), 5u);
    EXPECT_EQ(m.positions[4], (Vec3f{0.5f, 0.5f, 1.0f}));
    // Quad 0 3 2 1 fanned, then four triangles; the missing final -1 is fine.
    EXPECT_EQ(m.indices,
              (std::vector<std::uint32_t>{0, 3, 2, 0, 2, 1, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4}));
    const AttributeChannel* n = m.find(AttributeKind::Normal);
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(n->binding, Binding::PerCorner);
    EXPECT_EQ(n->indices,
              (std::vector<std::uint32_t>{0, 0, 0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4}));
    EXPECT_EQ(n->values.size(), 15u);
    const AttributeChannel* c = m.find(AttributeKind::Color);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->binding, Binding::PerFace);
    EXPECT_EQ(c->indices, (std::vector<std::uint32_t>{0, 0, 1, 2, 0, 1}));
    const AttributeChannel* t = m.find(AttributeKind::TexCoord);
    ASSERT_NE(t, nullptr);
    EXPECT_EQ(t->binding, Binding::PerCorner);
    EXPECT_EQ(t->components, 2);
    EXPECT_EQ(t->indices,
              (std::vector<std::uint32_t>{0, 3, 2, 0, 2, 1, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4}));
    ASSERT_GE(s.material, 0);
    const Material& mat = scene.materials[static_cast<std::size_t>(s.material)];
    EXPECT_EQ(mat.name, "Red");
    EXPECT_EQ(mat.base_color, (std::array<float, 4>{1, 0, 0, 0.75f}));
    EXPECT_EQ(mat.emissive, (std::array<float, 3>{0.1f, 0.2f, 0.3f}));
    EXPECT_EQ(mat.specular, (std::array<float, 3>{0.5f, 0.5f, 0.5f}));
    EXPECT_FLOAT_EQ(mat.ambient_intensity, 0.3f);
    EXPECT_FLOAT_EQ(mat.shininess, 0.7f);
    ASSERT_EQ(mat.base_color_texture, 0);
    EXPECT_EQ(scene.textures[0].uri, "wood.png");
    EXPECT_FALSE(scene.textures[0].repeat_s);
    EXPECT_TRUE(scene.textures[0].repeat_t);
    ASSERT_TRUE(mat.texture_transform.has_value());
    EXPECT_EQ(*mat.texture_transform, (std::array<float, 9>{2, 0, 0, 0, 2, 0, 1, 0, 1}));
    const Node* root = find_node(scene, "Transform", "Root");
    ASSERT_NE(root, nullptr);
    const Transform& tr = root->transform;
    EXPECT_EQ(tr.translation, (std::array<double, 3>{1, 2, 3}));
    EXPECT_NEAR(tr.rotation[2], std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(tr.rotation[3], std::sqrt(0.5), 1e-12);
    EXPECT_EQ(tr.scale, (std::array<double, 3>{2, 2, 2}));
    EXPECT_NEAR(tr.scale_orientation[0], std::sin(0.25), 1e-12);
    EXPECT_NEAR(tr.scale_orientation[3], std::cos(0.25), 1e-12);
    EXPECT_EQ(tr.center, (std::array<double, 3>{0.5, 0.5, 0.5}));
    // The shape is shared: three Shape nodes name shape 0.
    int refs = 0;
    for (const Node& node : scene.nodes)
        for (const std::uint32_t i : node.shapes) refs += i == 0;
    EXPECT_EQ(refs, 3);
    const Node* sw = find_node(scene, "Switch");
    ASSERT_NE(sw, nullptr);
    EXPECT_NE(text_of(sw->extra_fields).find("whichChoice"), std::string::npos);
}

}  // namespace

// ---- tokenizer ---------------------------------------------------------------

TEST(VrmlTokenizer, SkipsCommentsAndCommasAndTracksLineColumn) {
    const auto t = tokens("# c\n  a,b # x\n\t[1,-2.5e3]");
    ASSERT_EQ(t.size(), 6u);
    EXPECT_EQ(t[0].text, "a");
    EXPECT_EQ(t[0].line, 2u);
    EXPECT_EQ(t[0].column, 3u);
    EXPECT_EQ(t[1].text, "b");
    EXPECT_EQ(t[1].column, 5u);
    EXPECT_EQ(t[2].kind, detail::TokenKind::LBracket);
    EXPECT_EQ(t[2].line, 3u);
    EXPECT_EQ(t[2].column, 2u);
    EXPECT_EQ(t[4].text, "-2.5e3");
    EXPECT_EQ(t[4].kind, detail::TokenKind::Number);
}

TEST(VrmlTokenizer, DecodesStringEscapes) {
    const auto t = tokens(R"("a \"quoted\" \\ back")");
    ASSERT_EQ(t.size(), 1u);
    EXPECT_EQ(detail::decode_string(t[0]), "a \"quoted\" \\ back");
}

TEST(VrmlTokenizer, RejectsUnterminatedStringAtOpeningQuote) {
    Status s = Ok{};
    tokens("a\n  b \"never\n closed", &s);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, ErrorCode::Parse);
    EXPECT_EQ(s.error().where.line, 2u);
    EXPECT_EQ(s.error().where.column, 5u);
}

TEST(VrmlTokenizer, RejectsNulByte) {
    Status s = Ok{};
    tokens(std::string_view("a \0 b", 5), &s);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().where.column, 3u);
}

TEST(VrmlTokenizer, AcceptsHexIntegers) {
    std::int32_t v = 0;
    EXPECT_EQ(int_of("0x1F", v), detail::NumberError::None);
    EXPECT_EQ(v, 31);
    EXPECT_EQ(int_of("-0x10", v), detail::NumberError::None);
    EXPECT_EQ(v, -16);
    EXPECT_EQ(int_of("+7", v), detail::NumberError::None);
    EXPECT_EQ(v, 7);
}

TEST(VrmlTokenizer, RejectsInt32Overflow) {
    std::int32_t v = 0;
    EXPECT_EQ(int_of("99999999999", v), detail::NumberError::OutOfRange);
    EXPECT_EQ(int_of("2147483648", v), detail::NumberError::OutOfRange);
    EXPECT_EQ(int_of("-2147483648", v), detail::NumberError::None);
    EXPECT_EQ(v, INT32_MIN);
}

TEST(VrmlTokenizer, RejectsFractionWhereIntegerExpected) {
    std::int32_t v = 0;
    EXPECT_EQ(int_of("1.5", v), detail::NumberError::NotInteger);
    EXPECT_EQ(int_of("1x", v), detail::NumberError::Malformed);
}

TEST(VrmlTokenizer, RejectsNanAndInfinity) {
    float f = 0;
    EXPECT_EQ(detail::parse_float("1e999", f), detail::NumberError::OutOfRange);
    EXPECT_EQ(detail::parse_float("-inf", f), detail::NumberError::NotFinite);
    EXPECT_EQ(detail::parse_float("nan", f), detail::NumberError::NotFinite);
    EXPECT_EQ(detail::parse_float("+.5", f), detail::NumberError::None);
    EXPECT_EQ(f, 0.5f);
    // nan as a field value is an identifier, not a number.
    const auto r = read_text(
        std::string(kHeader) +
            "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 nan 0 ] } } }",
        "nan.wrl");
    expect_error_at(r, ErrorCode::Parse, 2, 64);
}

TEST(VrmlTokenizer, RejectsOverlongNumber) {
    const std::string text =
        std::string(kHeader) + "Transform { translation " + std::string(300, '1') + " 0 0 }";
    const auto r = read_text(text, "long.wrl");
    expect_error_at(r, ErrorCode::LimitExceeded, 2, 25);
}

TEST(VrmlTokenizer, NumbersIgnoreTheLocale) {
    // from_chars never reads the locale; a German locale must not change "0.5".
    const char* old = std::setlocale(LC_NUMERIC, nullptr);
    const std::string saved = old ? old : "C";
    if (!std::setlocale(LC_NUMERIC, "de_DE.UTF-8"))
        GTEST_SKIP() << "de_DE.UTF-8 locale not installed";
    float f = 0;
    const auto e = detail::parse_float("0.5", f);
    std::setlocale(LC_NUMERIC, saved.c_str());
    EXPECT_EQ(e, detail::NumberError::None);
    EXPECT_EQ(f, 0.5f);
}

// ---- parser: what it accepts ---------------------------------------------------

TEST(VrmlParser, ReadsEveryFieldOfAllFieldsFixture) {
    const auto r = read_fixture("wrl/all_fields.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    expect_all_fields_body(r->scene);
    EXPECT_EQ(r->scene.header_comment, "all fields");
    EXPECT_EQ(r->scene.source_format, Format::Vrml);
    ASSERT_EQ(r->scene.roots.size(), 6u);  // WorldInfo Viewpoint PROTO Root ROUTE ROUTE
    EXPECT_EQ(type_name(r->scene.nodes[r->scene.roots[2]]), "PROTO");
    EXPECT_EQ(text_of(r->scene.nodes[r->scene.roots[4]].verbatim),
              "ROUTE Clock.fraction_changed TO Mover.set_fraction");
    const Node* proto_instance = find_node(r->scene, "Thing");
    ASSERT_NE(proto_instance, nullptr);
    EXPECT_EQ(text_of(proto_instance->verbatim), "Thing { c 0 1 0 }");
}

TEST(VrmlParser, ReadsLodLevelsAndKeepsRangeAsExtraFields) {
    const auto r = read_fixture("wrl/lod.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const Node* lod = find_node(r->scene, "LOD");
    ASSERT_NE(lod, nullptr);
    EXPECT_EQ(lod->children.size(), 2u);
    EXPECT_EQ(text_of(lod->extra_fields), "range [ 10 ] center 0 0 1");
    const auto vrml = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(vrml);
    EXPECT_NE(vrml->find("level ["), std::string::npos);
    const auto x3dv = encode(r->scene, Format::X3dv);
    ASSERT_TRUE(x3dv);
    EXPECT_EQ(x3dv->find("level ["), std::string::npos);
}

TEST(VrmlParser, CcwFalseEqualsHandReversedTwin) {
    const auto a = read_fixture("wrl/ccw_false.wrl");
    const auto b = read_fixture("wrl/ccw_true_twin.wrl");
    ASSERT_TRUE(a) << a.error().to_string();
    ASSERT_TRUE(b) << b.error().to_string();
    expect_same_shapes(a->scene, b->scene, "ccw twins");
    // Every face of the pyramid now faces outwards (CCW seen from outside).
    const Mesh& m = a->scene.shapes[0].mesh;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto [i, j, k] = m.face(f);
        const Vec3f p = m.positions[i], q = m.positions[j], r = m.positions[k];
        const double nx =
            (double(q.y) - p.y) * (double(r.z) - p.z) - (double(q.z) - p.z) * (double(r.y) - p.y);
        const double ny =
            (double(q.z) - p.z) * (double(r.x) - p.x) - (double(q.x) - p.x) * (double(r.z) - p.z);
        const double nz =
            (double(q.x) - p.x) * (double(r.y) - p.y) - (double(q.y) - p.y) * (double(r.x) - p.x);
        const double cx = (p.x + q.x + r.x) / 3.0 - 0.5, cy = (p.y + q.y + r.y) / 3.0 - 0.5,
                     cz = (p.z + q.z + r.z) / 3.0 - 0.3;
        EXPECT_GT(nx * cx + ny * cy + nz * cz, 0) << "face " << f;
    }
}

TEST(VrmlParser, EarClipsConcavePolygons) {
    const auto r = read_fixture("wrl/concave.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& m = r->scene.shapes[0].mesh;
    ASSERT_EQ(m.face_count(), 4u);
    double area = 0;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto [i, j, k] = m.face(f);
        const Vec3f p = m.positions[i], q = m.positions[j], s = m.positions[k];
        const double a = 0.5 * ((double(q.x) - p.x) * (double(s.y) - p.y) -
                                (double(q.y) - p.y) * (double(s.x) - p.x));
        EXPECT_GT(a, 0) << "face " << f << " is flipped or degenerate";
        area += a;
    }
    EXPECT_DOUBLE_EQ(area, 3.0);  // the L shape, nothing outside it
}

TEST(VrmlParser, KeepsDefUseSharing) {
    const auto r = read_fixture("wrl/def_use.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const Scene& s = r->scene;
    ASSERT_EQ(s.shapes.size(), 2u);
    EXPECT_EQ(s.shapes[0].material, s.shapes[1].material);  // USE Blue
    // Part is under the root list and under the third Transform: one node, two parents.
    const Node* part = find_node(s, "Transform", "Part");
    ASSERT_NE(part, nullptr);
    const auto part_index = static_cast<std::uint32_t>(part - s.nodes.data());
    int parents = 0;
    for (const std::uint32_t root : s.roots) parents += root == part_index;
    for (const Node& n : s.nodes)
        for (const std::uint32_t c : n.children) parents += c == part_index;
    EXPECT_EQ(parents, 2);
}

TEST(VrmlParser, PerVertexColorsWithoutIndexArePerVertex) {
    const auto r = read_fixture("wrl/tetra.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const AttributeChannel* c = r->scene.shapes[0].mesh.find(AttributeKind::Color);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->binding, Binding::PerVertex);
    EXPECT_TRUE(c->indices.empty());
    EXPECT_TRUE(validate(r->scene.shapes[0].mesh));
}

TEST(VrmlParser, PassesThroughUnsupportedNodesVerbatim) {
    const auto r = read_fixture("wrl/passthrough.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const Scene& s = r->scene;
    ASSERT_EQ(s.shapes.size(), 1u);  // only the IndexedFaceSet is refined
    const Node* text = nullptr;
    for (const Node& n : s.nodes)
        if (text_of(n.verbatim).find("Text {") != std::string::npos) text = &n;
    ASSERT_NE(text, nullptr);
    EXPECT_EQ(text_of(text->verbatim),
              R"(Shape { geometry Text { string [ "hello, \"world\"" ] } })");
    EXPECT_EQ(syntax_of(text->verbatim), Format::Vrml);
    bool inline_reported = false;
    for (const Diagnostic& d : r->diagnostics)
        if (d.message.find("Inline") != std::string::npos) inline_reported = true;
    EXPECT_TRUE(inline_reported);
}

TEST(VrmlParser, ReadsX3dClassicHeaderStatements) {
    const auto r = read_fixture("x3d/all_fields.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.source_format, Format::X3dv);
    ASSERT_GE(r->scene.roots.size(), 4u);
    EXPECT_EQ(text_of(r->scene.nodes[r->scene.roots[0]].verbatim), "PROFILE Interchange");
    EXPECT_EQ(text_of(r->scene.nodes[r->scene.roots[1]].verbatim), "COMPONENT Navigation:2");
    EXPECT_EQ(syntax_of(r->scene.nodes[r->scene.roots[1]].verbatim), Format::X3dv);
    const AttributeChannel* c = r->scene.shapes[0].mesh.find(AttributeKind::Color);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->components, 4);
    EXPECT_EQ(c->binding, Binding::PerVertex);
}

TEST(VrmlParser, ReadsTriangleSets) {
    const auto r = read_fixture("x3d/triangle_sets.x3dv");
    ASSERT_TRUE(r) << r.error().to_string();
    const auto& sh = r->scene.shapes;
    ASSERT_EQ(sh.size(), 6u);
    EXPECT_EQ(sh[0].mesh.indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
    EXPECT_EQ(sh[0].mesh.find(AttributeKind::Color)->binding, Binding::PerFace);
    EXPECT_EQ(sh[1].mesh.indices, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(sh[2].mesh.indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
    EXPECT_EQ(sh[3].mesh.indices, (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3, 2, 3, 4}));
    EXPECT_EQ(sh[4].mesh.indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
    EXPECT_EQ(sh[5].mesh.indices, (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3}));
}

TEST(VrmlParser, DropsFacesWithFewerThanThreeVerticesAndReportsIt) {
    const auto r = read_text(
        std::string(kHeader) +
            "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }"
            " coordIndex [ 0 1 -1 -1 0 1 2 -1 2 ] } }",
        "drop.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes[0].mesh.face_count(), 1u);
    bool repaired = false;
    for (const Diagnostic& d : r->diagnostics) repaired |= d.kind == Diagnostic::Kind::Repair;
    EXPECT_TRUE(repaired);
}

TEST(VrmlParser, ReportsDuplicateFieldAndUsesTheLastValue) {
    const auto r = read_text(
        std::string(kHeader) + "Transform { translation 1 1 1\n translation 2 2 2 }", "dup.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.nodes[0].transform.translation, (std::array<double, 3>{2, 2, 2}));
    ASSERT_EQ(r->diagnostics.size(), 1u);
    EXPECT_EQ(r->diagnostics[0].where.line, 3u);
    EXPECT_EQ(r->diagnostics[0].where.column, 2u);
}

TEST(VrmlParser, ProtoNeverFailsTheParse) {
    const auto r = read_text(
        std::string(kHeader) +
            "PROTO P [ field SFNode n NULL eventIn SFBool go ] { Group { children IS n } }\n"
            "P { n Shape { } }\nDEF X P { }\nGroup { children [ USE X ] }",
        "proto.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.roots.size(), 4u);
}

TEST(VrmlParser, SniffsX3dHeaderEvenWithWrlExtension) {
    const auto r = read_text("#X3D V3.2 utf8\nPROFILE Immersive\nGroup { }\n", "x.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.source_format, Format::X3dv);
}

// ---- parser: what it rejects ----------------------------------------------------

TEST(VrmlParser, RejectsUnclosedBracket) {
    expect_error_at(read_fixture("bad/unclosed_bracket.wrl"), ErrorCode::Parse, 4, 30);
}

TEST(VrmlParser, RejectsEndOfFileInsideNode) {
    const auto r = read_fixture("bad/unclosed_node.wrl");
    expect_error_at(r, ErrorCode::Parse, 2, 11);
    EXPECT_NE(r.error().message.find("Transform"), std::string::npos);
}

TEST(VrmlParser, RejectsIndexPastCoordCount) {
    const auto r = read_fixture("bad/index_out_of_range.wrl");
    expect_error_at(r, ErrorCode::Parse, 6, 22);
    EXPECT_EQ(r.error().where.file, "index_out_of_range.wrl");
    EXPECT_EQ(r.error().message, "coordIndex[6] = 7 is past the 3 points of Coordinate \"body\"");
}

TEST(VrmlParser, RejectsBadNumber) {
    expect_error_at(read_fixture("bad/bad_number.wrl"), ErrorCode::Parse, 4, 48);
}

TEST(VrmlParser, RejectsFractionInMFInt32) {
    expect_error_at(read_fixture("bad/fraction_in_index.wrl"), ErrorCode::Parse, 5, 20);
}

TEST(VrmlParser, RejectsUseOfUndefinedName) {
    expect_error_at(read_fixture("bad/undefined_use.wrl"), ErrorCode::Parse, 4, 26);
}

TEST(VrmlParser, RejectsDefUseCycle) {
    const auto r = read_fixture("bad/def_use_cycle.wrl");
    expect_error_at(r, ErrorCode::Parse, 3, 37);
    EXPECT_NE(r.error().message.find("cycle"), std::string::npos);
}

TEST(VrmlParser, RejectsUnterminatedString) {
    expect_error_at(read_fixture("bad/unterminated_string.wrl"), ErrorCode::Parse, 3, 9);
}

TEST(VrmlParser, RejectsVrml1Header) {
    expect_error_at(read_fixture("bad/vrml1.wrl"), ErrorCode::Unsupported, 1, 1);
}

TEST(VrmlParser, RejectsBadX3dVersion) {
    expect_error_at(read_text("#X3D V9.0 utf8\nGroup { }\n", "v9.x3dv"), ErrorCode::Parse, 1, 1);
}

TEST(VrmlParser, RejectsNormalIndexWithOtherFaceStructure) {
    expect_error_at(read_fixture("bad/normal_index_mismatch.wrl"), ErrorCode::Parse, 7, 25);
}

TEST(VrmlParser, RejectsUnknownFieldOfKnownNode) {
    expect_error_at(read_fixture("bad/unknown_field.wrl"), ErrorCode::Parse, 4, 3);
}

TEST(VrmlParser, RejectsNegativeIndexOtherThanMinusOne) {
    const auto r = read_text(std::string(kHeader) +
                                 "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 "
                                 "0 ] } coordIndex [ 0 -2 0 ] } }",
                             "neg.wrl");
    expect_error_at(r, ErrorCode::Parse, 2, 87);
}

TEST(VrmlParser, RejectsTooFewPerFaceColors) {
    const auto r = read_text(
        std::string(kHeader) +
            "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n"
            " coordIndex [ 0 1 2 -1 0 2 1 ] colorPerVertex FALSE color Color { color [ 1 0 0 ] } } "
            "}",
        "colors.wrl");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
    EXPECT_EQ(r.error().where.line, 2u);
}

TEST(VrmlParser, RejectsTrailingGarbage) {
    expect_error_at(read_text(std::string(kHeader) + "Group { }\n}\n", "trail.wrl"),
                    ErrorCode::Parse, 3, 1);
}

TEST(VrmlParser, RejectsMissingHeader) {
    expect_error_at(read_text("Group { }\n", "nohead.wrl"), ErrorCode::Parse, 1, 1);
}

TEST(VrmlParser, RejectsDeepNesting) {
    std::string text = kHeader;
    text += nested("Group { children [\n", "", "] }\n", 300);
    const auto r = read_text(text, "deep.wrl");
    // The 257th Group (line 258) is one deeper than the default limit of 256.
    expect_error_at(r, ErrorCode::LimitExceeded, 258, 1);
    ReadOptions o;
    o.limits.max_depth = 10;
    expect_error_at(read_text(text, "deep.wrl", o), ErrorCode::LimitExceeded, 12, 1);
}

TEST(VrmlParser, RejectsDeepNestingInsidePassthroughNodes) {
    std::string text = std::string(kHeader) + "Unknown { a ";
    for (int i = 0; i < 100000; ++i) text += "[ ";
    const auto r = read_text(text, "deep_brackets.wrl");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded);
    EXPECT_EQ(r.error().where.line, 2u);
}

TEST(VrmlParser, RejectsMorePointsThanTheLimit) {
    ReadOptions o;
    o.limits.max_vertices = 2;
    const auto r = read_fixture("wrl/tetra.wrl", o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded);
    EXPECT_EQ(r.error().where.line, 6u);
}

// ---- writer ----------------------------------------------------------------------

TEST(VrmlWriter, GivesEveryShapeAnAppearanceAndMaterial) {
    const auto r = read_fixture("wrl/passthrough.wrl");  // its IndexedFaceSet has no appearance
    ASSERT_TRUE(r);
    const auto text = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(text);
    const auto at = text->find("IndexedFaceSet");
    ASSERT_NE(at, std::string::npos);
    const std::string before = text->substr(0, at);
    EXPECT_NE(before.rfind("material Material"), std::string::npos);
}

TEST(VrmlWriter, GivesPassthroughShapesAMaterialToo) {
    const auto r = read_text(std::string(kHeader) +
                                 "Shape { geometry Box { } }\n"
                                 "Shape { appearance Appearance { texture ImageTexture { url "
                                 "\"a.png\" } } geometry Sphere { } }\n"
                                 "Shape { appearance Appearance { material Material { diffuseColor "
                                 "1 0 0 } } geometry Cone { } }\n",
                             "prims.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    Diagnostics d;
    const auto text = encode(r->scene, Format::Vrml, &d);
    ASSERT_TRUE(text);
    EXPECT_NE(
        text->find("Shape { appearance Appearance { material Material { } } geometry Box { } }"),
        std::string::npos)
        << *text;
    EXPECT_NE(text->find("Appearance { material Material { } texture ImageTexture"),
              std::string::npos)
        << *text;
    EXPECT_NE(text->find("Appearance { material Material { diffuseColor 1 0 0 } }"),
              std::string::npos)
        << *text;
    EXPECT_EQ(d.size(), 2u);
    ASSERT_TRUE(read_text(*text, "prims2.wrl"));
}

TEST(VrmlWriter, WritesCcwTrueAndKeepsSolidAndCreaseAngle) {
    const auto r = read_fixture("wrl/ccw_false.wrl");
    ASSERT_TRUE(r);
    const auto text = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("ccw TRUE"), std::string::npos);
    EXPECT_EQ(text->find("ccw FALSE"), std::string::npos);
    const auto all = read_fixture("wrl/all_fields.wrl");
    ASSERT_TRUE(all);
    const auto t2 = encode(all->scene, Format::Vrml);
    ASSERT_TRUE(t2);
    EXPECT_NE(t2->find("solid FALSE"), std::string::npos);
    EXPECT_NE(t2->find("creaseAngle 0.5"), std::string::npos);
    EXPECT_NE(t2->find("colorPerVertex FALSE"), std::string::npos);
    EXPECT_NE(t2->find("normalIndex"), std::string::npos);
    EXPECT_NE(t2->find("texCoordIndex"), std::string::npos);
}

TEST(VrmlWriter, NumbersRoundTripBitExact) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<std::uint32_t> bits;
    Mesh m;
    for (int i = 0; i < 3000; ++i) {
        float v[3];
        for (float& x : v) {
            do {
                const std::uint32_t b = bits(rng);
                std::memcpy(&x, &b, sizeof x);
            } while (!std::isfinite(x));
        }
        m.positions.push_back({v[0], v[1], v[2]});
    }
    for (std::uint32_t i = 0; i + 2 < 3000; i += 3)
        m.indices.insert(m.indices.end(), {i, i + 1, i + 2});
    const Scene scene = Scene::from_mesh(m, "random");
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        const auto back = round_trip(scene, f);
        ASSERT_TRUE(back) << back.error().to_string();
        expect_same_mesh(scene.shapes[0].mesh, back->scene.shapes[0].mesh, to_string(f));
    }
}

TEST(VrmlWriter, ReemitsVerbatimNodesForClassicOutput) {
    const auto r = read_fixture("wrl/all_fields.wrl");
    ASSERT_TRUE(r);
    for (const Format f : {Format::Vrml, Format::X3dv}) {
        Diagnostics d;
        const auto text = encode(r->scene, f, &d);
        ASSERT_TRUE(text);
        EXPECT_NE(text->find("Viewpoint { position 0 0 10 description \"front\" }"),
                  std::string::npos);
        EXPECT_NE(text->find("ROUTE Mover.value_changed TO Root.set_translation"),
                  std::string::npos);
        EXPECT_NE(text->find("PROTO Thing"), std::string::npos);
        EXPECT_NE(text->find("whichChoice 0"), std::string::npos);
        EXPECT_NE(text->find(f == Format::Vrml ? "choice [" : "children ["), std::string::npos);
        EXPECT_TRUE(d.empty()) << d.front().to_string();
    }
}

TEST(VrmlWriter, ConvertsPassthroughNodesToXmlOrReportsThem) {
    const auto r = read_fixture("wrl/all_fields.wrl");
    ASSERT_TRUE(r);
    Diagnostics d;
    const auto text = encode(r->scene, Format::X3d, &d);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("<Viewpoint position='0 0 10' description='front'/>"), std::string::npos)
        << *text;
    EXPECT_NE(text->find("<ROUTE fromNode='Mover' fromField='value_changed' toNode='Root' "
                         "toField='set_translation'/>"),
              std::string::npos);
    EXPECT_NE(text->find("<Switch whichChoice='0'>"), std::string::npos);
    // PROTO and its instance have no sure XML form: reported, not written.
    bool proto = false, instance = false;
    for (const Diagnostic& x : d) {
        proto |= x.kind == Diagnostic::Kind::Loss && x.message.starts_with("PROTO Thing");
        instance |= x.kind == Diagnostic::Kind::Loss && x.message.starts_with("Thing");
    }
    EXPECT_TRUE(proto);
    EXPECT_TRUE(instance);
    EXPECT_EQ(text->find("<Thing"), std::string::npos);
}

TEST(VrmlWriter, KeepsDefUseForSharedShapesAndNodes) {
    const auto r = read_fixture("wrl/def_use.wrl");
    ASSERT_TRUE(r);
    const auto text = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("DEF Tri Shape"), std::string::npos);
    EXPECT_NE(text->find("USE Tri"), std::string::npos);
    EXPECT_NE(text->find("DEF Part Transform"), std::string::npos);
    EXPECT_NE(text->find("USE Part"), std::string::npos);
    EXPECT_NE(text->find("USE Blue"), std::string::npos);
}

TEST(VrmlWriter, NeverWritesBackgroundGroundColorWithoutGroundAngle) {
    const auto r = read_text(
        std::string(kHeader) + "Background {\n groundColor 0.1 0.2 0.4\n skyColor 0.1 0.2 0.4\n}\n",
        "bg.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    Diagnostics d;
    const auto text = encode(r->scene, Format::Vrml, &d);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("groundAngle"), std::string::npos) << *text;
    const auto back = read_text(*text, "bg2.wrl");
    ASSERT_TRUE(back) << back.error().to_string() << "\n" << *text;
}

TEST(VrmlWriter, SanitizesNamesThatAreNotVrmlIdentifiers) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.indices = {0, 1, 2};
    Scene s = Scene::from_mesh(m, "my mesh.001");
    s.nodes.push_back(s.nodes[0]);
    s.roots.push_back(1);  // the shape is now shared by two nodes
    const auto text = encode(s, Format::Vrml);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("USE my_mesh_001"), std::string::npos) << *text;
    const auto back = read_text(*text, "names.wrl");
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_EQ(back->scene.shapes.size(), 1u);
}

namespace {
// A scene as a glTF reader would build it: a node with two shapes, a matrix
// transform, PerFace texture coordinates, RGBA colours, a shape shared by two
// nodes, a textured material, and line and point shapes.
Scene built_scene() {
    Scene s;
    Mesh quad;
    quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    quad.indices = {0, 1, 2, 0, 2, 3};
    const AttributeChannel uv{
        "TEXCOORD_0", AttributeKind::TexCoord, Binding::PerFace, 2, {0, 0, 1, 1}, {0, 1}};
    const AttributeChannel rgba{"COLOR_0",
                                AttributeKind::Color,
                                Binding::PerVertex,
                                4,
                                {1, 0, 0, 1, 0, 1, 0, 0.5f, 0, 0, 1, 1, 1, 1, 1, 1},
                                {}};
    const AttributeChannel nrm{"NORMAL",
                               AttributeKind::Normal,
                               Binding::PerVertex,
                               3,
                               {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1},
                               {}};
    quad.attributes = {nrm, rgba, uv};
    Shape a;
    a.name = "quad";
    a.mesh = quad;
    a.material = 0;
    a.solid = false;
    Shape b = a;
    b.name = "";
    b.mesh.attributes.clear();
    b.material = -1;
    Shape lines;
    lines.mesh.positions = {{0, 0, 0}, {0, 0, 1}};
    lines.mesh.indices = {0, 1};
    lines.mode = PrimitiveMode::Lines;
    Shape points;
    points.mesh.positions = {{2, 0, 0}};
    points.mode = PrimitiveMode::Points;
    s.shapes = {a, b, lines, points};
    Material m;
    m.name = "mat 1";
    m.base_color = {0.5f, 0.25f, 1, 0.5f};
    m.base_color_texture = 0;
    s.materials.push_back(m);
    Texture t;
    t.uri = "images/albedo.png";
    s.textures.push_back(t);
    Node root;
    root.name = "root";
    root.transform.matrix = std::array<double, 16>{0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1};
    root.shapes = {0, 1};
    root.children = {1, 2};
    Node child;
    child.name = "child";
    child.transform.translation = {5, 0, 0};
    child.shapes = {0};  // shares shape 0 with root
    Node rest;
    rest.shapes = {2, 3};
    s.nodes = {root, child, rest};
    s.roots = {0};
    return s;
}
}  // namespace

TEST(VrmlWriter, WritesSceneBuiltInCodeInEveryFormat) {
    const Scene s = built_scene();
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        Diagnostics d;
        const auto text = encode(s, f, &d);
        ASSERT_TRUE(text) << text.error().to_string();
        const auto back = read_text(*text, "built" + extension(f));
        ASSERT_TRUE(back) << to_string(f) << ": " << back.error().to_string() << "\n" << *text;
        const Scene& r = back->scene;
        // Lines and points come back as passthrough shapes; the two meshes are refined shapes.
        ASSERT_EQ(r.shapes.size(), 2u) << *text;
        expect_same_mesh(r.shapes[1].mesh, s.shapes[1].mesh, "plain quad");
        const Mesh& q = r.shapes[0].mesh;
        EXPECT_EQ(q.positions, s.shapes[0].mesh.positions);
        const AttributeChannel* uv = q.find(AttributeKind::TexCoord);
        ASSERT_NE(uv, nullptr);
        EXPECT_EQ(uv->binding, Binding::PerCorner);  // PerFace texture coordinates are expanded
        EXPECT_EQ(uv->indices, (std::vector<std::uint32_t>{0, 0, 0, 1, 1, 1}));
        EXPECT_EQ(q.find(AttributeKind::Color)->components, f == Format::Vrml ? 3 : 4);
        const Material& m = r.materials[static_cast<std::size_t>(r.shapes[0].material)];
        EXPECT_EQ(m.base_color, (std::array<float, 4>{0.5f, 0.25f, 1, 0.5f}));
        EXPECT_EQ(r.textures.at(0).uri, "images/albedo.png");
        const Node* root = nullptr;
        for (const Node& n : r.nodes)
            if (n.name == "root") root = &n;
        ASSERT_NE(root, nullptr);
        const auto a = s.nodes[0].transform.to_matrix(), b = root->transform.to_matrix();
        for (int i = 0; i < 16; ++i) EXPECT_NEAR(a[i], b[i], 1e-12) << i;
        if (have_program("tovrmlx3d")) {
            const fs::path file = fs::temp_directory_path() /
                                  ("meshpost_built_" + std::to_string(::getpid()) + extension(f));
            std::ofstream(file, std::ios::binary) << *text;
            EXPECT_EQ(tovrmlx3d_stderr(file), "") << *text;
            std::error_code ec;
            fs::remove(file, ec);
            fs::remove(file.string() + ".stderr", ec);
        }
    }
}

// ---- round trips -----------------------------------------------------------------

namespace {
// What a format can hold: VRML97 has no ColorRGBA, so alpha is dropped (and reported).
Scene comparable(Scene s, Format out) {
    if (out != Format::Vrml) return s;
    for (Shape& shape : s.shapes)
        for (AttributeChannel& a : shape.mesh.attributes) {
            if (a.kind != AttributeKind::Color || a.components != 4) continue;
            std::vector<float> rgb;
            for (std::size_t i = 0; i + 3 < a.values.size(); i += 4)
                rgb.insert(rgb.end(), {a.values[i], a.values[i + 1], a.values[i + 2]});
            a.values = std::move(rgb);
            a.components = 3;
        }
    return s;
}
}  // namespace

TEST(VrmlRoundTrip, FixturesKeepTheirMeshesInEveryFormat) {
    for (const std::string& f : good_fixtures()) {
        const auto r = read_fixture(f);
        ASSERT_TRUE(r) << f << ": " << r.error().to_string();
        for (const Format out : {Format::Vrml, Format::X3dv, Format::X3d}) {
            const auto back = round_trip(r->scene, out);
            ASSERT_TRUE(back) << f << " -> " << to_string(out) << ": " << back.error().to_string();
            expect_same_shapes(comparable(r->scene, out), back->scene, f + " -> " + to_string(out));
            // And a second trip is a fixed point.
            const auto again = round_trip(back->scene, out);
            ASSERT_TRUE(again);
            expect_same_shapes(back->scene, again->scene, f + " -> " + to_string(out) + " twice");
        }
    }
}

TEST(VrmlRoundTrip, SharedModelsParseAndRoundTrip) {
    const auto files = shared_models();
    if (files.empty()) GTEST_SKIP() << "no VRML/X3D files under " << MESHPOST_SHARED_MODELS_DIR;
    for (const auto& path : files) {
        const auto r = read_scene(path);
        ASSERT_TRUE(r) << r.error().to_string();
        EXPECT_GT(r->scene.face_count(), 0u) << path;
        for (const Format out : {Format::Vrml, Format::X3dv, Format::X3d}) {
            const auto back = round_trip(r->scene, out);
            ASSERT_TRUE(back) << path << " -> " << to_string(out) << ": "
                              << back.error().to_string();
            expect_same_shapes(comparable(r->scene, out), back->scene,
                               path.string() + " -> " + to_string(out));
        }
    }
}

TEST(VrmlRoundTrip, SharedModelFaceCountsMatchTheManifest) {
    const fs::path root(MESHPOST_SHARED_MODELS_DIR);
    const std::pair<const char*, std::size_t> expected[] = {
        {"assimp-testmodels/WRL/Wuson.wrl", 3732},
        {"castle-engine-demo-models/vrml_2/teapot.wrl", 78 + 2 * 1468},
        {"castle-engine-demo-models/x3d/axis.x3d.gz", 3070 + 2 * 1577},
        {"castle-engine-demo-models/x3d/car/car.x3d", 98 + 2 * 118},
        {"castle-engine-demo-models/x3d/indexed_face_set_colors.x3dv", 2 * 28},
    };
    int found = 0;
    for (const auto& [rel, faces] : expected) {
        if (!fs::exists(root / rel)) continue;
        ++found;
        const auto r = read_scene(root / rel);
        ASSERT_TRUE(r) << r.error().to_string();
        EXPECT_EQ(r->scene.face_count(), faces) << rel;
    }
    if (!found) GTEST_SKIP() << "shared models absent under " << root;
}

// ---- independent parser ------------------------------------------------------------

TEST(VrmlExternal, TovrmlX3dReadsOurOutputWithoutWarnings) {
    if (!have_program("tovrmlx3d"))
        GTEST_SKIP()
            << "tovrmlx3d not installed (Debian package view3dscene; tools/setup.sh installs it)";
    const fs::path dir =
        fs::temp_directory_path() / ("meshpost_vrml_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::vector<std::pair<std::string, Scene>> inputs;
    for (const std::string& f : good_fixtures()) {
        // passthrough.wrl names an Inline and an EXTERNPROTO file that do not exist,
        // which tovrmlx3d tries to load; lod.wrl uses VRML97 LOD.level, which
        // tovrmlx3d 4.2 rejects (a Castle bug; the field is VRML97 6.26).
        if (f == "wrl/passthrough.wrl" || f == "wrl/lod.wrl") continue;
        const auto r = read_fixture(f);
        ASSERT_TRUE(r) << f;
        inputs.emplace_back(f, r->scene);
    }
    for (const auto& path : shared_models()) {
        const auto r = read_scene(path);
        ASSERT_TRUE(r) << path;
        inputs.emplace_back(path.filename().string(), r->scene);
    }
    int n = 0;
    for (const auto& [name, scene] : inputs) {
        for (const Format out : {Format::Vrml, Format::X3dv, Format::X3d}) {
            const auto text = encode(scene, out);
            ASSERT_TRUE(text);
            const fs::path file = dir / (std::to_string(n++) + extension(out));
            std::ofstream(file, std::ios::binary) << *text;
            const std::string err = tovrmlx3d_stderr(file);
            EXPECT_TRUE(err.empty()) << name << " -> " << to_string(out) << " (" << file << "):\n"
                                     << err;
        }
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
}

// ---- robustness ------------------------------------------------------------------

TEST(VrmlRobustness, MutatedFixturesNeverCrashAndErrorsHaveLocations) {
    // Byte flips, truncations and duplications of every good fixture: each read
    // either succeeds or fails with a located error (run under ASan/UBSan in CI).
    std::mt19937 rng(12345);
    const char* noise = "{}[]\"#,-.0123456789eE \nDEFUSE";
    for (const std::string& f : good_fixtures()) {
        const std::string base = read_file(fixture(f));
        for (int k = 0; k < 300; ++k) {
            std::string text = base;
            const int edits = 1 + static_cast<int>(rng() % 4);
            for (int e = 0; e < edits && !text.empty(); ++e) {
                const std::size_t at = rng() % text.size();
                switch (rng() % 4) {
                    case 0:
                        text[at] = noise[rng() % std::strlen(noise)];
                        break;
                    case 1:
                        text.resize(at);
                        break;
                    case 2:
                        text.insert(at, text.substr(at, rng() % 64));
                        break;
                    default:
                        text.erase(at, rng() % 16);
                        break;
                }
            }
            const auto r = read_text(text, fs::path(f).filename().string());
            if (r) {
                for (const Shape& s : r->scene.shapes)
                    EXPECT_TRUE(validate(s.mesh)) << f << " mutation " << k;
                const auto out = encode(r->scene, Format::X3d);
                EXPECT_TRUE(out) << f << " mutation " << k;
            } else {
                EXPECT_FALSE(r.error().where.file.empty()) << f << " mutation " << k;
                EXPECT_TRUE(r.error().where.line > 0 || r.error().where.has_byte_offset ||
                            r.error().code == ErrorCode::Unsupported)
                    << f << " mutation " << k << ": " << r.error().to_string();
            }
        }
    }
}

TEST(VrmlRobustness, MaximumNestingFitsInASmallThreadStack) {
    // ROBUSTNESS.md V7: the deepest accepted input (256 levels: 250 Transforms, the
    // Shape, its geometry and Coordinate) must not need a big stack.
    std::string text = kHeader;
    text += nested("Transform { children [\n",
                   "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, "
                   "0 1 0 ] } coordIndex [ 0 1 2 ] } }\n",
                   "] }\n", 250);
    EXPECT_EQ(read_and_write_on_a_small_stack(text, "deep_ok.wrl", Format::Vrml), "");
}
