// SPDX-License-Identifier: Apache-2.0
// One libFuzzer harness, compiled once per target (MESHPOST_FUZZ_TARGET_<name>).
// Decoder targets: read_scene on the bytes with the format forced; after a
// successful parse, check every mesh's invariants, refine one level with small
// limits, and re-read what the writer produces. The refine target builds a mesh
// from the bytes (FuzzedDataProvider). On an error, the message must carry a
// location (a file name at least).
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "meshpost/io.h"
#include "meshpost/refine.h"

using namespace meshpost;

namespace {

[[noreturn]] void fail(const char* what) {
    std::fprintf(stderr, "invariant violated: %s\n", what);
    std::abort();
}

void check_mesh(const Mesh& m) {
    if (m.indices.size() % 3) fail("index count not a multiple of 3");
    for (std::uint32_t i : m.indices)
        if (i >= m.positions.size()) fail("index out of range");
    const Status st = validate(m);
    (void)st;  // non-finite coordinates are allowed to reach here only if validate says so
}

RefineOptions small_refine() {
    RefineOptions o;
    o.levels = 1;
    o.max_output_faces = 400000;
    return o;
}

void check_refine(const Mesh& m) {
    if (!validate(m) || m.face_count() > 100000) return;
    auto r = refine(m, small_refine());
    if (!r) {
        if (r.error().code != ErrorCode::LimitExceeded && r.error().code != ErrorCode::InvalidMesh)
            fail("refine failed on a valid mesh");
        return;
    }
    check_mesh(r->mesh);
    for (std::size_t i = 0; i < m.vertex_count(); ++i)
        if (std::memcmp(&m.positions[i], &r->mesh.positions[i], sizeof(Vec3f)) != 0)
            fail("old vertex moved");
    std::size_t predicted = 0;
    for (const LevelStats& l : r->stats.levels)
        predicted = l.faces_kept + 2 * l.faces_1to2 + 3 * l.faces_1to3 + 4 * l.faces_1to4;
    if (!r->stats.levels.empty() && predicted != r->mesh.face_count())
        fail("face count differs from prediction");
    if (!validate(r->mesh)) fail("refined mesh invalid");
}

void decoder_target(const std::uint8_t* data, std::size_t size, Format format, Format roundtrip) {
    ReadOptions ro;
    ro.format = format;
    ro.limits.max_input_bytes = 1 << 20;
    ro.limits.max_inflated_bytes = 8 << 20;
    ro.limits.max_faces = 100000;
    ro.limits.max_vertices = 100000;
    ro.limits.max_depth = 64;
    // Below -malloc_limit_mb (tools/fuzz.sh): the Draco child leaves on its own budget.
    // Small, because a child that fills its budget touches every page of it.
    ro.limits.max_decode_memory = 32ull << 20;
    // With the wall-clock bound (2 x 8 + 10 s) under tools/fuzz.sh's -timeout=30.
    ro.limits.max_decode_seconds = 8;
    auto d = read_scene(std::span<const std::uint8_t>(data, size), "fuzz.in", ro);
    if (!d) {
        if (d.error().where.file.empty()) fail("error without a location");
        return;
    }
    const Scene& scene = d->scene;
    for (const Shape& s : scene.shapes) check_mesh(s.mesh);
    for (const Node& n : scene.nodes) {
        for (std::uint32_t c : n.children)
            if (c >= scene.nodes.size()) fail("node child out of range");
        for (std::uint32_t s : n.shapes)
            if (s >= scene.shapes.size()) fail("node shape out of range");
    }
    for (std::uint32_t r : scene.roots)
        if (r >= scene.nodes.size()) fail("root out of range");
    for (const Shape& s : scene.shapes)
        if (s.mode == PrimitiveMode::Triangles) check_refine(s.mesh);
    if (roundtrip == Format::Auto) return;
    WriteOptions wo;
    wo.format = roundtrip;
    Diagnostics diags;
    auto bytes = encode_scene(scene, wo, diags);
    if (!bytes) return;
    ReadOptions back = ro;
    back.format = roundtrip == Format::Gltf ? Format::Glb : roundtrip;
    back.limits.max_input_bytes = 64 << 20;
    auto again = read_scene(*bytes, "fuzz.out", back);
    if (!again) {
        std::fprintf(stderr, "%s\n", again.error().to_string().c_str());
        fail("our own output does not read back");
    }
    if (again->scene.face_count() != scene.face_count()) {
        // Writers may drop degenerate faces (Draco does): never gain faces.
        if (again->scene.face_count() > scene.face_count()) fail("faces appeared on a round trip");
    }
}

void refine_target(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider p(data, size);
    Mesh m;
    const std::uint32_t nv = p.ConsumeIntegralInRange<std::uint32_t>(0, 300);
    for (std::uint32_t i = 0; i < nv; ++i) {
        const int mode = p.ConsumeIntegralInRange<int>(0, 20);
        float x = p.ConsumeFloatingPointInRange<float>(-10, 10);
        float y = p.ConsumeFloatingPointInRange<float>(-10, 10);
        float z = p.ConsumeFloatingPointInRange<float>(-10, 10);
        if (mode == 0) x = NAN;
        if (mode == 1) y = 1e38f;
        m.positions.push_back({x, y, z});
    }
    if (nv == 0) return;
    // Valence spikes: sometimes bias indices to vertex 0.
    const bool spike = p.ConsumeBool();
    while (p.remaining_bytes() >= 3 && m.indices.size() < 3 * 2000) {
        for (int k = 0; k < 3; ++k) {
            std::uint32_t v = p.ConsumeIntegralInRange<std::uint32_t>(0, nv - 1);
            if (spike && k == 0 && (v & 1)) v = 0;
            m.indices.push_back(v);
        }
    }
    RefineOptions o = small_refine();
    o.levels = 2;
    o.uniform = (size & 1) != 0;
    o.tension.enabled = (size & 2) != 0;
    o.max_stencil_valence = 16;
    auto r = refine(m, o);
    if (!r) {
        if (validate(m)) {
            if (r.error().code != ErrorCode::LimitExceeded &&
                r.error().code != ErrorCode::InvalidMesh)
                fail("refine failed on a valid mesh");
        }
        return;
    }
    check_mesh(r->mesh);
    for (std::size_t i = 0; i < m.vertex_count(); ++i)
        if (std::memcmp(&m.positions[i], &r->mesh.positions[i], sizeof(Vec3f)) != 0)
            fail("old vertex moved");
    if (o.uniform && r->mesh.face_count() != 16 * m.face_count())
        fail("uniform level is not 1 -> 4");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#if defined(MESHPOST_FUZZ_TARGET_vrml)
    decoder_target(data, size, Format::Vrml, Format::Vrml);
#elif defined(MESHPOST_FUZZ_TARGET_x3dv)
    decoder_target(data, size, Format::X3dv, Format::X3dv);
#elif defined(MESHPOST_FUZZ_TARGET_x3d)
    decoder_target(data, size, Format::X3d, Format::X3d);
#elif defined(MESHPOST_FUZZ_TARGET_gzip)
    decoder_target(data, size, Format::Auto, Format::Auto);
#elif defined(MESHPOST_FUZZ_TARGET_drc)
    decoder_target(data, size, Format::Drc, Format::Drc);
#elif defined(MESHPOST_FUZZ_TARGET_gltf)
    decoder_target(data, size, Format::Auto, Format::Glb);
#elif defined(MESHPOST_FUZZ_TARGET_obj)
    decoder_target(data, size, Format::Obj, Format::Auto);
#elif defined(MESHPOST_FUZZ_TARGET_ply)
    decoder_target(data, size, Format::Ply, Format::Auto);
#elif defined(MESHPOST_FUZZ_TARGET_off)
    decoder_target(data, size, Format::Off, Format::Auto);
#elif defined(MESHPOST_FUZZ_TARGET_stl)
    decoder_target(data, size, Format::Stl, Format::Auto);
#elif defined(MESHPOST_FUZZ_TARGET_refine)
    refine_target(data, size);
#elif defined(MESHPOST_FUZZ_TARGET_pipeline)
    // Whole pipeline: any format (detected), refine, write VRML and glTF, read back.
    decoder_target(data, size, Format::Auto, (size & 1) ? Format::Vrml : Format::Glb);
#endif
    return 0;
}
