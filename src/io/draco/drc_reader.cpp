// SPDX-License-Identifier: Apache-2.0
// Raw Draco (.drc) input through draco::Decoder. Header and declared counts are
// checked first (drc_header.h); Draco's own messages are wrapped with the file name.
#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include <cmath>
#include <cstring>
#include <string>

#include "core/result_guard.h"
#include "io/draco/draco_convert.h"
#include "io/draco/drc_header.h"
#include "io/formats.h"
#include "io/sandbox/decode_guard.h"

namespace meshpost::detail {
namespace {

std::string num(std::uint64_t v) { return std::to_string(v); }

// Draco's varint: little-endian base-128, at most 5 bytes for 32 bits.
bool read_varint(std::span<const std::uint8_t> b, std::size_t& pos, std::uint64_t& out) {
    out = 0;
    for (int i = 0; i < 5; ++i) {
        if (pos >= b.size()) return false;
        const std::uint8_t byte = b[pos++];
        out |= std::uint64_t{byte & 0x7fu} << (7 * i);
        if ((byte & 0x80u) == 0) return true;
    }
    return false;
}

bool read_u32(std::span<const std::uint8_t> b, std::size_t& pos, std::uint64_t& out) {
    if (b.size() - pos < 4 || pos > b.size()) return false;
    std::uint32_t v = 0;
    std::memcpy(&v, b.data() + pos, 4);
    pos += 4;
    out = v;
    return true;
}

}  // namespace

Result<DracoHeader> parse_draco_header(std::span<const std::uint8_t> b, const ReadContext& ctx) {
    constexpr std::size_t kHeader = 11;
    if (b.size() < 5 || std::memcmp(b.data(), "DRACO", 5) != 0)
        return make_error(ErrorCode::Parse, "not a Draco file (no \"DRACO\" magic)",
                          ctx.at_byte(0));
    if (b.size() < kHeader)
        return make_error(
            ErrorCode::Parse,
            "truncated Draco header: " + num(b.size()) + " bytes, need " + num(kHeader),
            ctx.at_byte(b.size()));
    DracoHeader h;
    h.major = b[5];
    h.minor = b[6];
    h.geometry = b[7];
    h.method = b[8];
    h.flags = static_cast<std::uint16_t>(b[9] | (b[10] << 8));
    h.has_metadata = (h.flags & 0x8000u) != 0;
    const std::string version = num(h.major) + "." + num(h.minor);
    if (h.major < 1 || h.major > 2 || (h.major == 2 && h.minor > 2))
        return make_error(
            ErrorCode::Unsupported,
            "Draco bitstream version " + version + " is not supported (Draco 1.5 reads 1.0 to 2.2)",
            ctx.at_byte(5));
    if (h.geometry > 1)
        return make_error(ErrorCode::Parse, "unknown Draco geometry type " + num(h.geometry),
                          ctx.at_byte(7));
    if (h.method > 1)
        return make_error(
            ErrorCode::Parse,
            "unknown Draco encoder method " + num(h.method) + " (bitstream " + version + ")",
            ctx.at_byte(8));
    if (h.geometry != 1 || h.has_metadata) return h;
    // Connectivity header (Draco MeshSequentialDecoder / MeshEdgebreakerDecoderImpl).
    const bool v20 = h.major >= 2, v22 = h.major == 2 && h.minor >= 2;
    std::size_t pos = kHeader;
    std::uint64_t faces = 0, points = 0, skip = 0;
    auto count = [&](std::uint64_t& out) {
        return v22 || (v20 && h.method == 1) ? read_varint(b, pos, out) : read_u32(b, pos, out);
    };
    bool ok = true;
    if (h.method == 0) {
        ok = (v22 ? read_varint(b, pos, faces) : read_u32(b, pos, faces)) &&
             (v22 ? read_varint(b, pos, points) : read_u32(b, pos, points));
    } else {
        ok = pos < b.size();
        ++pos;                             // traversal decoder type
        if (ok && !v22) ok = count(skip);  // num_new_vertices (dropped in 2.2)
        ok = ok && count(points) && count(faces);
    }
    if (!ok)
        return make_error(
            ErrorCode::Parse,
            "truncated Draco file: connectivity header is cut at " + num(b.size()) + " bytes",
            ctx.at_byte(b.size()));
    h.declared_faces = faces;
    h.declared_points = points;
    return h;
}

Result<DracoHeader> check_draco_header(std::span<const std::uint8_t> bytes,
                                       const ReadContext& ctx) {
    MESHPOST_ASSIGN_OR_RETURN(DracoHeader h, parse_draco_header(bytes, ctx));
    if (ctx.options == nullptr) return h;
    const Limits& lim = ctx.options->limits;
    if (h.declared_faces && *h.declared_faces > lim.max_faces)
        return make_error(ErrorCode::LimitExceeded,
                          "Draco header declares " + num(*h.declared_faces) +
                              " faces, over the limit of " + num(lim.max_faces) +
                              " (raise it with --max-faces)",
                          ctx.at_byte(11));
    if (h.declared_points && *h.declared_points > 3 * lim.max_vertices)
        return make_error(ErrorCode::LimitExceeded,
                          "Draco header declares " + num(*h.declared_points) +
                              " points, over the limit of " + num(3 * lim.max_vertices) +
                              " (3 x --max-vertices)",
                          ctx.at_byte(11));
    return h;
}

namespace {

// Decodes in whatever process it is called in (run_guarded's child by default).
Result<Mesh> decode_drc(std::span<const std::uint8_t> bytes, const DracoHeader& h,
                        const ReadContext& ctx) {
    const std::string version = num(h.major) + "." + num(h.minor);
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::Decoder decoder;
    // The quantized integers come with their grid; dequantize_positions() then
    // computes the same floats Draco would, and keeps the grid for restore().
    decoder.SetSkipAttributeTransform(draco::GeometryAttribute::POSITION);
    auto wrap = [&](const draco::Status& st) {
        return make_error(ErrorCode::Parse,
                          "Draco " + version + (h.method == 1 ? " edgebreaker" : " sequential") +
                              " decode failed: " + st.error_msg_string() + " (file is " +
                              num(bytes.size()) + " bytes; truncated or corrupt?)",
                          ctx.at());
    };
    if (h.geometry == 0) {
        auto pc = decoder.DecodePointCloudFromBuffer(&buffer);
        if (!pc.ok()) return wrap(pc.status());
        if (ctx.options != nullptr && ctx.options->point_clouds) {
            // As a mesh without faces: every point its own vertex (no welding).
            draco::Mesh points;
            static_cast<draco::PointCloud&>(points).Copy(*pc.value());
            MESHPOST_ASSIGN_OR_RETURN(const Quantization q, dequantize_positions(points, ctx));
            FromDracoOptions opt;
            opt.what = "Draco point cloud";
            MESHPOST_ASSIGN_OR_RETURN(Mesh mesh, mesh_from_draco(points, ctx, opt));
            mesh.quantization = q;
            return mesh;
        }
        return make_error(ErrorCode::Unsupported,
                          "Draco point cloud (" + num(pc.value()->num_points()) +
                              " points, no faces): nothing to refine",
                          ctx.at());
    }
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) return wrap(decoded.status());
    draco::Mesh& dm = *decoded.value();
    MESHPOST_ASSIGN_OR_RETURN(const Quantization quantization, dequantize_positions(dm, ctx));
    if (h.declared_faces && *h.declared_faces != dm.num_faces())
        return make_error(ErrorCode::Parse,
                          "Draco header declares " + num(*h.declared_faces) + " faces but " +
                              num(dm.num_faces()) + " were decoded",
                          ctx.at());
    if (dm.num_faces() == 0)
        return make_error(
            ErrorCode::Unsupported,
            "Draco mesh with " + num(dm.num_points()) + " points and no faces: nothing to refine",
            ctx.at());
    FromDracoOptions opt;
    opt.weld_duplicate_positions = true;  // D12: Draco splits points at seams
    opt.what = "Draco";
    MESHPOST_ASSIGN_OR_RETURN(Mesh mesh, mesh_from_draco(dm, ctx, opt));
    mesh.quantization = quantization;
    // The simplification error `meshpost roundtrip` records (Mesh::source_error).
    double source_error = 0;
    if (const draco::GeometryMetadata* md = dm.GetMetadata();
        md != nullptr && md->GetEntryDouble(std::string(kSourceErrorKey), &source_error)) {
        if (std::isfinite(source_error) && source_error >= 0)
            mesh.source_error = source_error;
        else
            ctx.report(Diagnostic::Kind::Warning, "Draco metadata " + std::string(kSourceErrorKey) +
                                                      " is not a finite distance >= 0; ignored");
    }
    return mesh;
}

}  // namespace

Result<Scene> read_drc(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    return guard_exceptions(
        {.out_of_memory = "out of memory while decoding Draco", .threw = "Draco decoder threw: "},
        ctx.at(), [&]() -> Result<Scene> {
            MESHPOST_ASSIGN_OR_RETURN(const DracoHeader h, check_draco_header(bytes, ctx));
            const std::string version = num(h.major) + "." + num(h.minor);
            // D3: Draco 1.5.5 allocates from counts deep in the bitstream that the
            // header check cannot see; decode under a memory and CPU budget.
            MESHPOST_ASSIGN_OR_RETURN(
                Mesh mesh,
                run_guarded_mesh([&](const ReadContext& c) { return decode_drc(bytes, h, c); }, ctx,
                                 "Draco"));
            const std::string stem = name_stem(ctx.name);
            Scene scene = Scene::from_mesh(std::move(mesh), stem);
            scene.shapes[0].source_node =
                "Draco " + version + (h.method == 1 ? " edgebreaker" : " sequential");
            if (h.geometry == 0) {  // ReadOptions::point_clouds
                scene.shapes[0].mode = PrimitiveMode::Points;
                scene.shapes[0].source_node = "Draco " + version + " point cloud";
            }
            return scene;
        });
}

}  // namespace meshpost::detail
