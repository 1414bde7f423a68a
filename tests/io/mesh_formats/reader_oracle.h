// SPDX-License-Identifier: Apache-2.0
// For the reader tests: the old paths (Draco's decoders + mesh_from_draco, run
// in-process) as oracles, and a mesh comparison that allows only one-ulp float
// differences (Draco's own number parser sums digits in double; ours rounds
// correctly), counted.
#pragma once

#include <draco/core/decoder_buffer.h>
#include <draco/io/obj_decoder.h>
#include <draco/io/ply_decoder.h>
#include <draco/io/stl_decoder.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "io/draco/draco_convert.h"
#include "io/formats.h"
#include "io_helpers.h"

namespace meshpost::test {

inline std::vector<std::uint8_t> file_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
}

inline std::vector<std::uint8_t> text_bytes(const std::string& s) {
    return std::vector<std::uint8_t>(s.begin(), s.end());
}

/// Draco's decoder for `format` (Obj, Ply, Stl) + mesh_from_draco, as
/// decode_with_draco ran them; nullopt when Draco refuses the file.
inline std::optional<Mesh> through_draco(const std::vector<std::uint8_t>& bytes, Format format,
                                         const detail::ReadContext& ctx) {
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    std::unique_ptr<draco::Mesh> dm;
    detail::FromDracoOptions opt;
    opt.report_weld = false;
    if (format == Format::Obj) {
        dm = std::make_unique<draco::Mesh>();
        draco::ObjDecoder dec;
        dec.set_deduplicate_input_values(false);
        if (!dec.DecodeFromBuffer(&buffer, dm.get()).ok()) return std::nullopt;
        opt.what = "OBJ";
    } else if (format == Format::Ply) {
        dm = std::make_unique<draco::Mesh>();
        draco::PlyDecoder dec;
        if (!dec.DecodeFromBuffer(&buffer, dm.get()).ok()) return std::nullopt;
        opt.what = "PLY";
    } else {
        draco::StlDecoder dec;
        auto r = dec.DecodeFromBuffer(&buffer);
        if (!r.ok()) return std::nullopt;
        dm = std::move(r).value();
        opt.what = "STL";
        opt.weld_duplicate_positions = true;
    }
    auto m = detail::mesh_from_draco(*dm, ctx, opt);
    if (!m) return std::nullopt;
    return std::move(*m);
}

/// Floats equal, or one ulp apart (counted in `ulps`).
inline bool near_floats(std::span<const float> a, std::span<const float> b, std::size_t& ulps) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (std::bit_cast<std::uint32_t>(a[i]) == std::bit_cast<std::uint32_t>(b[i])) continue;
        const auto d = static_cast<std::int64_t>(std::bit_cast<std::int32_t>(a[i])) -
                       std::bit_cast<std::int32_t>(b[i]);
        if (d != 1 && d != -1) return false;
        ++ulps;
    }
    return true;
}

struct Tally {
    std::size_t files = 0, floats = 0, ulps = 0;
};

/// The same mesh: positions and channel values (one ulp allowed and counted), faces,
/// channel names, kinds, bindings, components and indices.
inline void expect_same_mesh(const Mesh& m, const Mesh& oracle, const std::string& what, Tally& t) {
    ++t.files;
    static_assert(sizeof(Vec3f) == 12);
    const std::span<const float> pa(reinterpret_cast<const float*>(m.positions.data()),
                                    3 * m.positions.size());
    const std::span<const float> pb(reinterpret_cast<const float*>(oracle.positions.data()),
                                    3 * oracle.positions.size());
    t.floats += pa.size();
    EXPECT_TRUE(near_floats(pa, pb, t.ulps))
        << what << ": positions " << m.positions.size() << " vs " << oracle.positions.size();
    EXPECT_EQ(m.indices, oracle.indices) << what;
    ASSERT_EQ(m.attributes.size(), oracle.attributes.size()) << what;
    for (std::size_t i = 0; i < m.attributes.size(); ++i) {
        const AttributeChannel& a = m.attributes[i];
        const AttributeChannel& b = oracle.attributes[i];
        SCOPED_TRACE(what + ": " + b.name);
        EXPECT_EQ(a.name, b.name);
        EXPECT_EQ(a.kind, b.kind);
        EXPECT_EQ(a.binding, b.binding);
        EXPECT_EQ(int(a.components), int(b.components));
        t.floats += a.values.size();
        EXPECT_TRUE(near_floats(a.values, b.values, t.ulps));
        EXPECT_EQ(a.indices, b.indices);
    }
}

/// Every fixture (but fixtures/bad) and shared model under 8 MiB whose extension is
/// one of `exts`.
inline std::vector<fs::path> sample_files(std::initializer_list<const char*> exts) {
    std::vector<fs::path> out;
    auto take = [&](const fs::directory_entry& e) {
        if (!e.is_regular_file() || e.file_size() >= (8u << 20)) return;
        if (e.path().parent_path().filename() == "bad") return;
        for (const char* x : exts)
            if (e.path().extension() == x) out.push_back(e.path());
    };
    for (const auto& e : fs::recursive_directory_iterator(MESHPOST_FIXTURES_DIR)) take(e);
    if (fs::exists(kModels))
        for (const auto& e : fs::recursive_directory_iterator(kModels)) take(e);
    return out;
}

}  // namespace meshpost::test
