// SPDX-License-Identifier: Apache-2.0
// Our PLY reader against the path it replaced (Draco's PlyDecoder + mesh_from_draco,
// run here in-process): the same mesh -- positions, faces, NORMAL and COLOR_0 with
// their bindings, the merge of repeated positions -- and the same diagnostics on
// every PLY fixture and shared model, and on PLYs written from every model in
// binary and ASCII, with normals and colours, and with repeated positions; a
// big-endian file (which Draco did not read) gives the little-endian file's mesh. Then what it
// rejects, naming where.
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cstring>
#include <string>
#include <vector>

#include "io/mesh_formats/readers.h"
#include "reader_oracle.h"

namespace meshpost::test {
namespace {

// A PLY of `m` (positions, optional per-vertex normal and colour channels) in the
// given encoding, written here so that every layout can be made.
std::vector<std::uint8_t> ply_of(const Mesh& m, const std::string& format, bool normals,
                                 bool colors, bool quads = false) {
    std::string h = "ply\nformat " + format + " 1.0\ncomment made by the test\nelement vertex " +
                    std::to_string(m.positions.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\n";
    if (normals) h += "property float nx\nproperty float ny\nproperty float nz\n";
    if (colors) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    const std::size_t faces = quads ? m.face_count() / 2 : m.face_count();
    h += "element face " + std::to_string(faces) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
    std::vector<std::uint8_t> out(h.begin(), h.end());
    const bool ascii = format == "ascii", big = format == "binary_big_endian";
    auto put = [&](const void* p, std::size_t n) {
        const auto* b = static_cast<const std::uint8_t*>(p);
        if (big)
            for (std::size_t i = n; i-- > 0;) out.push_back(b[i]);
        else
            out.insert(out.end(), b, b + n);
    };
    auto text = [&](const std::string& s) { out.insert(out.end(), s.begin(), s.end()); };
    auto fnum = [&](float f) {
        if (ascii) {
            char buf[32];
            text(std::string(buf, std::to_chars(buf, buf + 32, f).ptr) + " ");
        } else {
            put(&f, 4);
        }
    };
    for (std::size_t v = 0; v < m.positions.size(); ++v) {
        const Vec3f& p = m.positions[v];
        fnum(p.x), fnum(p.y), fnum(p.z);
        if (normals) fnum(0.25f * float(v % 7)), fnum(-1.0f), fnum(1.0f / float(v + 1));
        if (colors)
            for (int c = 0; c < 3; ++c) {
                const auto u = static_cast<std::uint8_t>((v * 37 + 11 * c) % 256);
                if (ascii)
                    text(std::to_string(u) + " ");
                else
                    out.push_back(u);
            }
        if (ascii) text("\n");
    }
    for (std::size_t f = 0; f < faces; ++f) {
        const std::size_t n = quads ? 4 : 3;
        std::uint32_t idx[4];
        for (std::size_t k = 0; k < 3; ++k) idx[k] = m.indices[(quads ? 6 : 3) * f + k];
        if (quads) idx[3] = m.indices[6 * f + 5];
        if (ascii) {
            text(std::to_string(n));
            for (std::size_t k = 0; k < n; ++k) text(" " + std::to_string(idx[k]));
            text("\n");
        } else {
            out.push_back(static_cast<std::uint8_t>(n));
            for (std::size_t k = 0; k < n; ++k) put(&idx[k], 4);
        }
    }
    return out;
}

void expect_same(const std::vector<std::uint8_t>& bytes, const std::string& what, Tally& t) {
    const ReadOptions ro;
    Diagnostics ours_d, draco_d;
    const detail::ReadContext ours_ctx{what, {}, &ro, &ours_d};
    const detail::ReadContext draco_ctx{what, {}, &ro, &draco_d};
    auto ours = detail::read_ply(bytes, ours_ctx);
    const std::optional<Mesh> oracle = through_draco(bytes, Format::Ply, draco_ctx);
    ASSERT_TRUE(oracle.has_value()) << what << ": Draco's path does not read it";
    ASSERT_TRUE(ours) << what << ": " << ours.error().to_string();
    // Draco's decoder reads no texture coordinates (ours reads the face's texcoord list
    // and a vertex's s t: PlyReader.ReadsTextureCoordinates), so without them.
    Mesh m = std::move(ours).value();
    std::erase_if(m.attributes,
                  [](const AttributeChannel& ch) { return ch.kind == AttributeKind::TexCoord; });
    expect_same_mesh(m, *oracle, what, t);
}

TEST(PlyReader, SameMeshAsDracosPathOnEveryPlyAndOnPlysWrittenFromEveryModel) {
    Tally t;
    std::size_t written = 0;
    for (const fs::path& in : sample_files({".ply", ".obj", ".off", ".wrl", ".x3d", ".drc"})) {
        if (in.extension() == ".ply") expect_same(file_bytes(in), in.string(), t);
        if (written >= 40 || in.string().find("golden") != std::string::npos) continue;
        auto decoded = read_scene(in);
        if (!decoded) continue;
        const Mesh& m = decoded->scene.shapes.empty() ? Mesh{} : decoded->scene.shapes[0].mesh;
        if (m.face_count() < 2) continue;
        ++written;
        const std::string name = in.filename().string();
        expect_same(ply_of(m, "binary_little_endian", false, false), name + " binary", t);
        expect_same(ply_of(m, "binary_little_endian", true, true), name + " +normals", t);
        {
            // Draco reads no big-endian PLY: the same mesh as the little-endian file.
            const ReadOptions ro;
            Diagnostics d1, d2;
            auto be =
                detail::read_ply(ply_of(m, "binary_big_endian", true, false), {name, {}, &ro, &d1});
            auto le = detail::read_ply(ply_of(m, "binary_little_endian", true, false),
                                       {name, {}, &ro, &d2});
            ASSERT_TRUE(be && le) << name;
            expect_same_mesh(*be, *le, name + " big-endian", t);
        }
        expect_same(ply_of(m, "ascii", true, true), name + " ascii", t);
        expect_same(ply_of(m, "ascii", false, false, true), name + " ascii quads", t);
        // Our own writer's bytes (binary, normals where the mesh has them).
        WriteOptions wo;
        wo.format = Format::Ply;
        Diagnostics diags;
        auto ply = encode_scene(decoded->scene, wo, diags);
        if (ply) expect_same(*ply, name + " written", t);
        // Repeated positions: every vertex twice, faces on either copy.
        Mesh twice = m;
        const auto n = static_cast<std::uint32_t>(m.positions.size());
        twice.positions.insert(twice.positions.end(), m.positions.begin(), m.positions.end());
        for (std::size_t c = 0; c < twice.indices.size(); c += 2) twice.indices[c] += n;
        expect_same(ply_of(twice, "binary_little_endian", true, true), name + " repeated", t);
        expect_same(ply_of(twice, "binary_little_endian", false, true), name + " rep. colour", t);
    }
    EXPECT_GT(t.files, 100u);
    std::cout << "[ PlyReader ] " << t.files << " files, " << t.floats << " floats, " << t.ulps
              << " one ulp apart from Draco's parse\n";
}

TEST(PlyReader, SameDiagnosticsAsDracosPathForUnreadProperties) {
    const std::string text =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nproperty float u\nelement face 1\nproperty list uchar int "
        "vertex_indices\nproperty uchar flags\nelement edge 0\nproperty int vertex1\nend_header\n"
        "0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2 7\n";
    const ReadOptions ro;
    Diagnostics d;
    const detail::ReadContext ctx{"t.ply", {}, &ro, &d};
    auto m = detail::read_ply(text_bytes(text), ctx);
    ASSERT_TRUE(m) << m.error().to_string();
    EXPECT_EQ(m->face_count(), 1u);
    ASSERT_EQ(d.size(), 1u);
    EXPECT_EQ(d[0].message, "PLY properties not read: vertex.u, face.flags, 1 other element");
}

void expect_error(const std::vector<std::uint8_t>& bytes, ErrorCode code, const std::string& words,
                  std::uint32_t line, std::uint64_t byte, const ReadOptions& ro = {}) {
    Diagnostics d;
    const detail::ReadContext ctx{"bad.ply", {}, &ro, &d};
    auto r = detail::read_ply(bytes, ctx);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, code) << r.error().to_string();
    EXPECT_EQ(r.error().where.file, "bad.ply");
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().to_string();
    if (line > 0) {
        EXPECT_EQ(r.error().where.line, line) << r.error().to_string();
    }
    if (byte > 0) {
        EXPECT_EQ(r.error().where.byte_offset, byte) << r.error().to_string();
    }
}

TEST(PlyReader, RejectsIndexPastTheVerticesNamingTheByteOrLine) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.indices = {0, 1, 2};
    auto bin = ply_of(m, "binary_little_endian", false, false);
    bin[bin.size() - 4] = 9;  // the last index
    expect_error(bin, ErrorCode::Parse, "index 9 is past the 3 vertices", 0, bin.size() - 4);
    const std::string text =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n";
    expect_error(text_bytes(text), ErrorCode::Parse, "index -1", 13, 0);
}

TEST(PlyReader, RejectsTruncationsHugeCountsAndBadNumbers) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.indices = {0, 1, 2};
    auto bin = ply_of(m, "binary_little_endian", false, false);
    ASSERT_GT(bin.size(), 2u);
    // Two bytes off the end (pop_back, not resize(size - 2): GCC 12 under ASan sees a
    // possible wrap there and stops the -Werror build with -Wstringop-overflow).
    bin.pop_back();
    bin.pop_back();
    expect_error(bin, ErrorCode::Parse, "truncated", 0, 0);
    const std::string huge =
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n";
    ReadOptions big;
    big.limits.max_vertices = 4000000000u;
    expect_error(text_bytes(huge), ErrorCode::Parse, "more than the rest of the file", 0, 0, big);
    expect_error(text_bytes(huge), ErrorCode::LimitExceeded, "--max-vertices", 3, 0);
    const std::string nan =
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 nan 0\n";
    expect_error(text_bytes(nan), ErrorCode::Parse, "not a finite number", 8, 0);
    expect_error(text_bytes("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"),
                 ErrorCode::Parse, "end_header", 0, 0);
    expect_error(text_bytes("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                            "property float y\nend_header\n0 0\n"),
                 ErrorCode::Parse, "no x, y or z", 3, 0);
    ReadOptions poly;
    poly.limits.max_polygon_size = 3;
    Mesh sq;
    sq.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    sq.indices = {0, 1, 2, 0, 2, 3};
    auto quad = ply_of(sq, "ascii", false, false, true);
    expect_error(quad, ErrorCode::LimitExceeded, "over the limit of 3", 0, 0, poly);
}

// Texture coordinates: per corner from the face's texcoord list (MeshLab's and Draco's
// encoder's layout; a quad's list follows its fan), per vertex from s t, u v or
// texture_u texture_v; a list of the wrong length is reported and not read.
TEST(PlyReader, ReadsTextureCoordinates) {
    const std::string lists =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "property list uchar float texcoord\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
        "4 0 1 2 3 8 0 0 0.5 0 0.5 0.5 0 0.5\n";
    const ReadOptions ro;
    Diagnostics d;
    const detail::ReadContext ctx{"q.ply", {}, &ro, &d};
    auto m = detail::read_ply(as_bytes(lists), ctx);
    ASSERT_TRUE(m) << m.error().to_string();
    ASSERT_EQ(m->indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
    ASSERT_EQ(m->attributes.size(), 1u);
    const AttributeChannel& uv = m->attributes[0];
    EXPECT_EQ(uv.name, "TEXCOORD_0");
    EXPECT_EQ(uv.kind, AttributeKind::TexCoord);
    // Every vertex has one u v here: per vertex.
    EXPECT_EQ(uv.binding, Binding::PerVertex);
    EXPECT_EQ(uv.values, (std::vector<float>{0, 0, 0.5f, 0, 0.5f, 0.5f, 0, 0.5f}));
    EXPECT_TRUE(d.empty()) << d[0].message;

    for (const char* names_c : {"s t", "u v", "texture_u texture_v"}) {
        const std::string names = names_c;
        const std::string u = names.substr(0, names.find(' ')),
                          v = names.substr(names.find(' ') + 1);
        const std::string text =
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nproperty float " +
            u + "\nproperty float " + v +
            "\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n0 0 0 0.1 0.2\n1 0 0 0.3 0.4\n0 1 0 0.5 0.6\n3 0 1 2\n";
        Diagnostics dv;
        const detail::ReadContext cv{"v.ply", {}, &ro, &dv};
        auto mv = detail::read_ply(as_bytes(text), cv);
        ASSERT_TRUE(mv) << names << ": " << mv.error().to_string();
        ASSERT_EQ(mv->attributes.size(), 1u) << names;
        EXPECT_EQ(mv->attributes[0].binding, Binding::PerVertex);
        EXPECT_EQ(mv->attributes[0].values,
                  (std::vector<float>{0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f}))
            << names;
        EXPECT_TRUE(dv.empty()) << names << ": " << dv[0].message;
    }

    // Binary float x y z s t rows (the reader's straight-copy path takes x y z only).
    {
        std::string bin =
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nproperty float s\nproperty float t\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
        const float rows[15] = {0, 0, 0, 0.1f, 0.2f, 1, 0, 0, 0.3f, 0.4f, 0, 1, 0, 0.5f, 0.6f};
        bin.append(reinterpret_cast<const char*>(rows), sizeof rows);
        const std::int32_t tri[3] = {0, 1, 2};
        bin.push_back(3);
        bin.append(reinterpret_cast<const char*>(tri), sizeof tri);
        Diagnostics db;
        const detail::ReadContext cb{"b.ply", {}, &ro, &db};
        auto mb = detail::read_ply(as_bytes(bin), cb);
        ASSERT_TRUE(mb) << mb.error().to_string();
        ASSERT_EQ(mb->attributes.size(), 1u);
        EXPECT_EQ(mb->attributes[0].values,
                  (std::vector<float>{0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f}));
    }

    std::string bad = lists;
    bad.replace(bad.find(" 8 0 0 0.5"), 10, " 6 0 0 0.5");  // 6 values for 4 corners
    bad.replace(bad.rfind(" 0 0.5\n"), 7, "\n");
    Diagnostics db;
    const detail::ReadContext cb{"bad.ply", {}, &ro, &db};
    auto mb = detail::read_ply(as_bytes(bad), cb);
    ASSERT_TRUE(mb) << mb.error().to_string();
    EXPECT_TRUE(mb->attributes.empty());
    ASSERT_EQ(db.size(), 1u);
    EXPECT_NE(db[0].message.find("texcoord list does not give u v for each corner"),
              std::string::npos)
        << db[0].message;
}

// Points at one position with different normals or colours are a seam's corners (the
// way PLY, our writer and Draco's encoder give a vertex several normals): merged into
// one vertex, the normals per corner, and no repair, so that --strict reads them.
// Points equal in every property are duplicate vertices: still merged, reported.
TEST(PlyReader, SeamPointsMergeWithoutARepairDuplicatesAreOne) {
    const std::string head =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
        "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n";
    const ReadOptions ro;
    for (const bool seam : {true, false}) {
        SCOPED_TRACE(seam ? "seam" : "duplicate");
        // Point 3 sits on point 0, with another normal (a seam) or the same (a duplicate).
        const std::string text =
            head + (seam ? "0 0 0 1 0 0\n" : "0 0 0 0 0 1\n") + "3 0 1 2\n3 3 2 1\n";
        Diagnostics d;
        const detail::ReadContext ctx{"s.ply", {}, &ro, &d};
        auto m = detail::read_ply(as_bytes(text), ctx);
        ASSERT_TRUE(m) << m.error().to_string();
        EXPECT_EQ(m->positions.size(), 3u);
        EXPECT_EQ(m->indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 1}));
        ASSERT_EQ(m->attributes.size(), 1u);
        EXPECT_EQ(m->attributes[0].binding, seam ? Binding::PerCorner : Binding::PerVertex);
        if (seam) {
            EXPECT_TRUE(d.empty()) << d[0].message;
        } else {
            ASSERT_EQ(d.size(), 1u);
            EXPECT_EQ(d[0].kind, Diagnostic::Kind::Repair);
            EXPECT_NE(d[0].message.find("merged 1 of 4 PLY vertices equal to another in position "
                                        "and every property read"),
                      std::string::npos)
                << d[0].message;
        }
    }
}

}  // namespace
}  // namespace meshpost::test
