// SPDX-License-Identifier: Apache-2.0
// The plain binary PLY reader against the path it short-cuts (Draco's PlyDecoder
// + mesh_from_draco, run here in-process): the same mesh -- positions bit for bit,
// faces, channels, diagnostics -- on every PLY fixture and shared model, and on
// binary PLYs written from every OBJ/OFF model; files outside its subset are left
// to Draco (nullopt).
#include <draco/core/decoder_buffer.h>
#include <draco/io/ply_decoder.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "io/draco/draco_convert.h"
#include "io/mesh_formats/ply_plain.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
}

// The old path's mesh: Draco's PLY decoder and our conversion, as decode_with_draco.
std::optional<Mesh> through_draco(const std::vector<std::uint8_t>& bytes,
                                  const detail::ReadContext& ctx) {
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::Mesh dm;
    draco::PlyDecoder dec;
    if (!dec.DecodeFromBuffer(&buffer, &dm).ok()) return std::nullopt;
    detail::FromDracoOptions opt;
    opt.what = "PLY";
    opt.report_weld = false;
    auto m = detail::mesh_from_draco(dm, ctx, opt);
    if (!m) return std::nullopt;
    return std::move(*m);
}

// Returns true if the fast path took the file (and then checks it against Draco).
bool check(const std::vector<std::uint8_t>& bytes, const std::string& what) {
    ReadOptions ro;
    Diagnostics fast_diags, draco_diags;
    const detail::ReadContext fast_ctx{what, {}, &ro, &fast_diags};
    const detail::ReadContext draco_ctx{what, {}, &ro, &draco_diags};
    std::optional<Mesh> fast = detail::read_plain_binary_ply(bytes, fast_ctx);
    if (!fast) return false;
    std::optional<Mesh> oracle = through_draco(bytes, draco_ctx);
    EXPECT_TRUE(oracle.has_value()) << what << ": Draco rejects a file the fast path reads";
    if (!oracle) return true;
    EXPECT_EQ(fast->positions.size(), oracle->positions.size()) << what;
    if (fast->positions.size() == oracle->positions.size()) {
        EXPECT_EQ(0, std::memcmp(fast->positions.data(), oracle->positions.data(),
                                 fast->positions.size() * sizeof(Vec3f)))
            << what;
    }
    EXPECT_EQ(fast->indices, oracle->indices) << what;
    EXPECT_EQ(fast->attributes.size(), oracle->attributes.size()) << what;
    EXPECT_EQ(fast_diags.size(), draco_diags.size()) << what;
    return true;
}

TEST(PlyReader, SameMeshAsDracosPathOnEveryPlyAndOnPlysWrittenFromEveryModel) {
    std::size_t fast = 0, files = 0;
    std::vector<fs::path> sources;
    const fs::path fixtures = MESHPOST_FIXTURES_DIR;
    for (const char* dir : {"wrl", "x3d", "examples"})
        for (const auto& e : fs::directory_iterator(fixtures / dir))
            if (e.is_regular_file()) sources.push_back(e.path());
    if (fs::exists(kModels))
        for (const auto& e : fs::recursive_directory_iterator(kModels)) {
            const std::string ext = e.path().extension().string();
            if (e.is_regular_file() && e.file_size() < (8u << 20) &&
                (ext == ".ply" || ext == ".obj" || ext == ".off"))
                sources.push_back(e.path());
        }
    for (const fs::path& in : sources) {
        if (in.extension() == ".ply") {
            ++files;
            fast += check(bytes_of(in), in.string()) ? 1 : 0;
        }
        // Our own binary PLY of the model, positions only (the fast path's subset).
        auto decoded = read_scene(in);
        if (!decoded) continue;
        for (Shape& s : decoded->scene.shapes) s.mesh.attributes.clear();
        WriteOptions wo;
        wo.format = Format::Ply;
        Diagnostics diags;
        auto ply = encode_scene(decoded->scene, wo, diags);
        if (!ply) continue;
        ++files;
        fast += check(*ply, in.string() + " as PLY") ? 1 : 0;
    }
    EXPECT_GT(fast, 20u) << "of " << files << " PLY files";
}

TEST(PlyReader, LeavesEverythingElseToDraco) {
    ReadOptions ro;
    Diagnostics diags;
    const detail::ReadContext ctx{"t.ply", {}, &ro, &diags};
    auto make = [](const std::string& header, std::size_t vertices, bool duplicate,
                   std::uint8_t corners = 3) {
        std::vector<std::uint8_t> b(header.begin(), header.end());
        for (std::size_t v = 0; v < vertices; ++v) {
            const float p[3] = {duplicate ? 0.0f : float(v), 1.0f, 2.0f};
            const auto* q = reinterpret_cast<const std::uint8_t*>(p);
            b.insert(b.end(), q, q + 12);
        }
        b.push_back(corners);
        for (std::uint32_t i = 0; i < corners; ++i) {
            const auto* q = reinterpret_cast<const std::uint8_t*>(&i);
            b.insert(b.end(), q, q + 4);
        }
        return b;
    };
    const std::string good =
        "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty "
        "float y\nproperty float z\nelement face 1\nproperty list uchar int "
        "vertex_indices\nend_header\n";
    EXPECT_TRUE(detail::read_plain_binary_ply(make(good, 4, false), ctx).has_value());
    EXPECT_FALSE(detail::read_plain_binary_ply(make(good, 4, true), ctx))
        << "repeated positions: Draco merges them";
    EXPECT_FALSE(detail::read_plain_binary_ply(make(good, 3, false), ctx)) << "short";
    auto longer = make(good, 4, false);
    longer.push_back(0);
    EXPECT_FALSE(detail::read_plain_binary_ply(longer, ctx)) << "trailing byte";
    std::string ascii = good;
    ascii.replace(ascii.find("binary_little_endian"), 20, "ascii");
    EXPECT_FALSE(detail::read_plain_binary_ply(make(ascii, 4, false), ctx));
    std::string normals = good;
    normals.insert(normals.find("element face"), "property float nx\n");
    EXPECT_FALSE(detail::read_plain_binary_ply(make(normals, 4, false), ctx));
    auto quad = make(good, 4, false, 4);
    EXPECT_FALSE(detail::read_plain_binary_ply(quad, ctx)) << "polygon";
    ReadOptions tight;
    tight.limits.max_vertices = 3;
    const detail::ReadContext tight_ctx{"t.ply", {}, &tight, &diags};
    EXPECT_FALSE(detail::read_plain_binary_ply(make(good, 4, false), tight_ctx)) << "limit";
}

}  // namespace
}  // namespace meshpost::test
