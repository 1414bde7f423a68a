// SPDX-License-Identifier: Apache-2.0
// Issue #7: attribute channels survive every writer. Each format that can hold a
// channel must give back the same number of channels, the same kinds and, corner
// by corner, the same values (within quantisation for Draco and OBJ's 6 decimals);
// a per-face binding stays per face where the format has one, and a per-corner
// texture seam stays a seam. A channel a format cannot hold is named in a Loss.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "io_helpers.h"
#include "meshpost/meshpost.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

enum class ColorBinding { PerVertex, PerFace };

// A 5x5 grid over [0,1]^2 lifted onto a bump, with unit per-vertex normals, a
// per-corner TEXCOORD_0 with a seam along x = 0.5 (the right half is its own
// chart, shifted by +0.25 in u) and RGB colours bound per vertex or per face.
Mesh attributed_grid(ColorBinding colors, bool tangents = false) {
    constexpr int kN = 4;
    Mesh m;
    auto height = [](float x, float y) { return 0.25f * x * (1 - x) + 0.125f * y * y; };
    for (int i = 0; i <= kN; ++i)
        for (int j = 0; j <= kN; ++j) {
            const float x = float(j) / kN, y = float(i) / kN;
            m.positions.push_back({x, y, height(x, y)});
        }
    auto id = [](int i, int j) { return std::uint32_t(i * (kN + 1) + j); };
    for (int i = 0; i < kN; ++i)
        for (int j = 0; j < kN; ++j) {
            for (const std::uint32_t v : {id(i, j), id(i, j + 1), id(i + 1, j + 1)})
                m.indices.push_back(v);
            for (const std::uint32_t v : {id(i, j), id(i + 1, j + 1), id(i + 1, j)})
                m.indices.push_back(v);
        }
    AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, {}, {}};
    for (const Vec3f& p : m.positions) {
        // Gradient of the height field: (-dh/dx, -dh/dy, 1), normalised.
        const double gx = -(0.25 - 0.5 * p.x), gy = -0.25 * p.y;
        const double l = std::sqrt(gx * gx + gy * gy + 1);
        n.values.insert(n.values.end(), {float(gx / l), float(gy / l), float(1 / l)});
    }
    AttributeChannel uv{"TEXCOORD_0", AttributeKind::TexCoord, Binding::PerCorner, 2, {}, {}};
    std::map<std::pair<std::uint32_t, int>, std::uint32_t> uv_of;  // (vertex, chart) -> value
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto t = m.face(f);
        float cx = 0;
        for (const std::uint32_t v : t) cx += m.positions[v].x / 3;
        const int chart = cx > 0.5f ? 1 : 0;
        for (const std::uint32_t v : t) {
            const auto [it, is_new] =
                uv_of.try_emplace({v, chart}, std::uint32_t(uv.value_count()));
            if (is_new) {
                const Vec3f& p = m.positions[v];
                uv.values.push_back(0.5f * p.x + 0.25f * float(chart));
                uv.values.push_back(0.75f * p.y);
            }
            uv.indices.push_back(it->second);
        }
    }
    AttributeChannel c{"COLOR_0", AttributeKind::Color, Binding::PerVertex, 3, {}, {}};
    if (colors == ColorBinding::PerVertex) {
        for (const Vec3f& p : m.positions) c.values.insert(c.values.end(), {p.x, p.y, 0.5f});
    } else {
        c.binding = Binding::PerFace;
        // Four colours, each used by several faces (an indexed palette).
        c.values = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0};
        for (std::size_t f = 0; f < m.face_count(); ++f) c.indices.push_back(f % 4);
    }
    m.attributes = {std::move(n), std::move(uv), std::move(c)};
    if (tangents) {
        // Unit xyz with alternating handedness, per vertex.
        AttributeChannel t{"TANGENT", AttributeKind::Tangent, Binding::PerVertex, 4, {}, {}};
        for (std::size_t v = 0; v < m.vertex_count(); ++v)
            t.values.insert(t.values.end(), {0.6f, 0.0f, -0.8f, v % 2 ? 1.0f : -1.0f});
        m.attributes.push_back(std::move(t));
    }
    return m;
}

std::span<const float> corner_value(const Mesh& m, const AttributeChannel& ch, std::size_t f,
                                    int k) {
    switch (ch.binding) {
        case Binding::PerVertex:
            return ch.value(m.indices[3 * f + k]);
        case Binding::PerFace:
            return ch.value(ch.indices[f]);
        case Binding::PerCorner:
            return ch.value(ch.indices[3 * f + k]);
    }
    return {};
}

struct FormatCase {
    const char* extension;
    bool normals, texcoords, colors, tangents;
    bool per_face_kept;  ///< reads a per-face channel back as per face
    bool facet_normals;  ///< the format stores its own face normals (STL): read back as such
    float position_tol, normal_tol, texcoord_tol, color_tol;
};

std::vector<FormatCase> formats() {
    constexpr float kExact = 0;
    return {
        {"gltf", true, true, true, true, false, false, kExact, kExact, kExact, kExact},
        {"glb", true, true, true, true, false, false, kExact, kExact, kExact, kExact},
        {"wrl", true, true, true, false, true, false, kExact, kExact, kExact, kExact},
        {"x3d", true, true, true, false, true, false, kExact, kExact, kExact, kExact},
        {"x3dv", true, true, true, false, true, false, kExact, kExact, kExact, kExact},
        // Default quantisation: 14 bits positions, 10 normals, 12 texcoords, 8 colours.
        {"drc", true, true, true, true, false, false, 2e-4f, 1e-2f, 1e-3f, 1.0f / 255},
        {"obj", true, true, false, false, false, false, 1e-6f, 1e-6f, 1e-6f, 0},
        // Texture coordinates as the face's texcoord list; colours 8-bit.
        {"ply", true, true, true, false, false, false, kExact, kExact, kExact, 0.5f / 255 + 1e-6f},
        {"off", false, false, false, false, false, false, kExact, 0, 0, 0},
        {"stl", false, false, false, false, false, true, kExact, 0, 0, 0},
    };
}

bool kept(const FormatCase& fc, AttributeKind kind) {
    return kind == AttributeKind::Normal     ? fc.normals
           : kind == AttributeKind::TexCoord ? fc.texcoords
           : kind == AttributeKind::Tangent  ? fc.tangents
                                             : fc.colors;
}

// Output vertex -> input vertex with the nearest position (the grid spacing is
// 0.25, far above every tolerance).
std::vector<std::uint32_t> match_vertices(const Mesh& in, const Mesh& out) {
    std::vector<std::uint32_t> map(out.vertex_count());
    for (std::size_t o = 0; o < out.vertex_count(); ++o) {
        double best = 1e300;
        for (std::size_t i = 0; i < in.vertex_count(); ++i) {
            const Vec3f a = in.positions[i], b = out.positions[o];
            const double d = std::hypot(a.x - b.x, a.y - b.y, a.z - b.z);
            if (d < best) best = d, map[o] = std::uint32_t(i);
        }
    }
    return map;
}

void check_roundtrip(const FormatCase& fc, ColorBinding colors, bool tangents = false) {
    SCOPED_TRACE(std::string(fc.extension) +
                 (colors == ColorBinding::PerFace ? " per-face colours" : " per-vertex colours") +
                 (tangents ? " + tangents" : ""));
    const Mesh in = attributed_grid(colors, tangents);
    ASSERT_TRUE(validate(in));
    const TempDir tmp;
    const fs::path file = tmp.path / (std::string("grid.") + fc.extension);
    auto written = write_scene(Scene::from_mesh(in, "grid"), file);
    ASSERT_TRUE(written) << written.error().to_string();
    const Diagnostics& diags = *written;
    auto read = read_scene(file);
    ASSERT_TRUE(read) << read.error().to_string();
    ASSERT_EQ(read->scene.shapes.size(), 1u);
    const Mesh& out = read->scene.shapes[0].mesh;
    ASSERT_EQ(out.face_count(), in.face_count());

    // Channel count and kinds.
    std::size_t expected = 0;
    for (const AttributeChannel& ch : in.attributes) {
        if (kept(fc, ch.kind)) {
            ++expected;
            EXPECT_NE(out.find(ch.kind), nullptr) << ch.name << " is missing";
            EXPECT_FALSE(has_diagnostic(diags, Diagnostic::Kind::Loss, ch.name))
                << ch.name << " is kept but reported lost";
        } else {
            EXPECT_TRUE(has_diagnostic(diags, Diagnostic::Kind::Loss, ch.name))
                << "no Loss diagnostic names " << ch.name;
        }
    }
    std::vector<AttributeChannel> out_channels = out.attributes;
    if (fc.facet_normals) {
        // STL's facet normals come back as a Normal channel constant per face; the
        // input's per-vertex normals are reported lost above.
        const AttributeChannel* fn = out.find(AttributeKind::Normal);
        ASSERT_NE(fn, nullptr);
        for (std::size_t f = 0; f < out.face_count(); ++f) {
            const auto n0 = corner_value(out, *fn, f, 0);
            for (int k = 1; k < 3; ++k)
                EXPECT_TRUE(std::equal(n0.begin(), n0.end(), corner_value(out, *fn, f, k).begin()));
        }
        std::erase_if(out_channels,
                      [](const AttributeChannel& ch) { return ch.kind == AttributeKind::Normal; });
    }
    ASSERT_EQ(out_channels.size(), expected);
    for (const AttributeChannel& o : out_channels) {
        const AttributeChannel* i = in.find(o.kind);
        ASSERT_NE(i, nullptr) << "unexpected channel " << o.name;
        EXPECT_EQ(o.components, i->components) << o.name;
        if (i->binding == Binding::PerFace && fc.per_face_kept) {
            EXPECT_EQ(o.binding, Binding::PerFace) << o.name;
        }
    }

    // Positions, and corner values face by face.
    const std::vector<std::uint32_t> vmap = match_vertices(in, out);
    std::map<std::array<std::uint32_t, 3>, std::size_t> face_of;
    for (std::size_t f = 0; f < in.face_count(); ++f) face_of[in.face(f)] = f;
    std::size_t unmatched = 0, value_errors = 0;
    double worst_position = 0;
    for (std::size_t fo = 0; fo < out.face_count(); ++fo) {
        const auto t = out.face(fo);
        for (const std::uint32_t v : t) {
            const Vec3f a = in.positions[vmap[v]], b = out.positions[v];
            worst_position =
                std::max<double>(worst_position, std::hypot(a.x - b.x, a.y - b.y, a.z - b.z));
        }
        // The same face, in any rotation (orientation must be kept).
        int rot = -1;
        std::size_t fi = 0;
        for (int r = 0; r < 3 && rot < 0; ++r) {
            const auto it = face_of.find({vmap[t[r]], vmap[t[(r + 1) % 3]], vmap[t[(r + 2) % 3]]});
            if (it != face_of.end()) rot = r, fi = it->second;
        }
        if (rot < 0) {
            ++unmatched;
            continue;
        }
        for (const AttributeChannel& o : out_channels) {
            const AttributeChannel& i = *in.find(o.kind);
            const float tol = o.kind == AttributeKind::Normal || o.kind == AttributeKind::Tangent
                                  ? fc.normal_tol
                              : o.kind == AttributeKind::TexCoord ? fc.texcoord_tol
                                                                  : fc.color_tol;
            for (int k = 0; k < 3; ++k) {
                const auto vo = corner_value(out, o, fo, (k + rot) % 3);
                const auto vi = corner_value(in, i, fi, k);
                for (std::size_t c = 0; c < vi.size(); ++c)
                    if (!(std::fabs(vo[c] - vi[c]) <= tol)) {
                        if (value_errors++ < 5)
                            ADD_FAILURE() << o.name << " face " << fi << " corner " << k
                                          << " component " << c << ": " << vo[c] << " != " << vi[c];
                    }
            }
        }
    }
    EXPECT_EQ(unmatched, 0u) << "output faces that are no input face in the same orientation";
    EXPECT_EQ(value_errors, 0u);
    EXPECT_LE(worst_position, fc.position_tol);

    // The texture seam is still there: the seam column has two u values per vertex.
    if (fc.texcoords) {
        const AttributeChannel* uv = out.find(AttributeKind::TexCoord);
        ASSERT_NE(uv, nullptr);
        std::map<std::uint32_t, std::vector<float>> us;
        for (std::size_t f = 0; f < out.face_count(); ++f)
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t v = vmap[out.indices[3 * f + k]];
                if (std::fabs(in.positions[v].x - 0.5f) < 1e-6f)
                    us[v].push_back(corner_value(out, *uv, f, k)[0]);
            }
        ASSERT_EQ(us.size(), 5u);
        for (auto& [v, u] : us) {
            const auto [lo, hi] = std::minmax_element(u.begin(), u.end());
            EXPECT_NEAR(*hi - *lo, 0.25f, 2 * fc.texcoord_tol + 1e-6f) << "seam at vertex " << v;
        }
    }
}

}  // namespace

TEST(AttributeRoundtrip, EveryWriterKeepsPerVertexColours) {
    for (const FormatCase& fc : formats()) check_roundtrip(fc, ColorBinding::PerVertex);
}

TEST(AttributeRoundtrip, EveryWriterKeepsPerFaceColours) {
    for (const FormatCase& fc : formats()) check_roundtrip(fc, ColorBinding::PerFace);
}

TEST(AttributeRoundtrip, TangentsReachTheFormatsThatHoldThem) {
    for (const FormatCase& fc : formats()) check_roundtrip(fc, ColorBinding::PerVertex, true);
}
