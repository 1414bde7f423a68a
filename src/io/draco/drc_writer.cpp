// SPDX-License-Identifier: Apache-2.0
// Raw Draco (.drc) output through draco::Encoder: quantization bits per attribute
// from WriteOptions, speed = 10 - compression level (Draco's own tools' rule).
#include <draco/compression/encode.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include <memory>
#include <string>

#include "core/result_guard.h"
#include "core/scene_graph.h"
#include "io/draco/draco_convert.h"
#include "io/draco/draco_options.h"
#include "io/formats.h"

namespace meshpost::detail {

Status check_draco_options(const WriteOptions& o) {
    const std::pair<const char*, int> bits[] = {{"position", o.draco_position_bits},
                                                {"normal", o.draco_normal_bits},
                                                {"texcoord", o.draco_texcoord_bits},
                                                {"colour", o.draco_color_bits},
                                                {"generic", o.draco_generic_bits}};
    for (const auto& [name, b] : bits)
        if (b < 0 || b > 30)
            return make_error(ErrorCode::Usage, std::string("Draco ") + name +
                                                    " quantization bits " + std::to_string(b) +
                                                    " is outside 0..30 (0 = lossless)");
    if (o.draco_compression_level < 0 || o.draco_compression_level > 10)
        return make_error(ErrorCode::Usage, "Draco compression level " +
                                                std::to_string(o.draco_compression_level) +
                                                " is outside 0..10");
    return Ok{};
}

int draco_bits_for(const WriteOptions& o, AttributeKind kind) {
    switch (kind) {
        case AttributeKind::Normal:
        case AttributeKind::Tangent:
            return o.draco_normal_bits;
        case AttributeKind::TexCoord:
            return o.draco_texcoord_bits;
        case AttributeKind::Color:
            return o.draco_color_bits;
        case AttributeKind::Joints:
        case AttributeKind::Id:
            return 0;  // integer data: never quantize
        case AttributeKind::Weights:
        case AttributeKind::MorphDelta:
        case AttributeKind::Generic:
            return o.draco_generic_bits;
    }
    return o.draco_generic_bits;
}

namespace {

Result<std::vector<EncodedFile>> encode_drc(const Scene& scene, const WriteOptions& options,
                                            const std::string& main_name,
                                            Diagnostics& diagnostics) {
    MESHPOST_TRY(check_draco_options(options));
    MESHPOST_ASSIGN_OR_RETURN(const Mesh mesh,
                              flatten_scene(scene, "Draco", main_name, diagnostics));
    std::size_t degenerate = 0;
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
        const auto t = mesh.face(f);
        degenerate += (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) ? 1 : 0;
    }
    const bool edgebreaker = options.draco_compression_level > 0;
    if (degenerate > 0)
        diagnostics.push_back({Diagnostic::Kind::Loss,
                               "Draco output: " + std::to_string(degenerate) +
                                   " faces with a repeated vertex are dropped by Draco's encoder",
                               {main_name}});
    const std::size_t unreferenced = count_unreferenced_vertices(mesh);
    if (unreferenced > 0 && edgebreaker)
        diagnostics.push_back({Diagnostic::Kind::Loss,
                               "Draco output: " + std::to_string(unreferenced) +
                                   " vertices used by no face are dropped by Draco's mesh coder",
                               {main_name}});
    ToDracoOptions to;
    to.name_extended_types = true;
    MESHPOST_ASSIGN_OR_RETURN(const std::unique_ptr<draco::Mesh> dm, mesh_to_draco(mesh, to));
    if (mesh.source_error > 0) {
        // After the attributes: AddMetadata would replace their metadata.
        if (dm->metadata() == nullptr) dm->AddMetadata(std::make_unique<draco::GeometryMetadata>());
        dm->metadata()->AddEntryDouble(std::string(kSourceErrorKey), mesh.source_error);
    }
    MESHPOST_ASSIGN_OR_RETURN(std::vector<std::uint8_t> bytes,
                              encode_draco_mesh(*dm, mesh, options));
    return std::vector<EncodedFile>{EncodedFile{"", std::move(bytes)}};
}

}  // namespace

Result<std::vector<EncodedFile>> write_drc(const Scene& scene, const WriteOptions& options,
                                           const std::string& main_name, Diagnostics& diagnostics) {
    return guard_exceptions(
        {.out_of_memory = "out of memory while encoding Draco", .threw = "Draco encoder threw: "},
        SourceLocation{main_name},
        [&] { return encode_drc(scene, options, main_name, diagnostics); });
}

Result<std::vector<std::uint8_t>> encode_draco_mesh(const draco::Mesh& dm, const Mesh& mesh,
                                                    const WriteOptions& options) {
    draco::Encoder encoder;
    const int speed = 10 - options.draco_compression_level;
    encoder.SetSpeedOptions(speed, speed);
    if (options.draco_position_bits > 0)
        encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION,
                                         options.draco_position_bits);
    for (const AttributeChannel& ch : mesh.attributes) {
        const int b = draco_bits_for(options, ch.kind);
        if (b <= 0) continue;
        draco::GeometryAttribute::Type t = draco::GeometryAttribute::GENERIC;
        switch (ch.kind) {
            case AttributeKind::Normal:
                t = draco::GeometryAttribute::NORMAL;
                break;
            case AttributeKind::TexCoord:
                t = draco::GeometryAttribute::TEX_COORD;
                break;
            case AttributeKind::Color:
                t = draco::GeometryAttribute::COLOR;
                break;
            case AttributeKind::Tangent:
                t = draco::GeometryAttribute::TANGENT;
                break;
            case AttributeKind::Weights:
                t = draco::GeometryAttribute::WEIGHTS;
                break;
            default:
                break;
        }
        encoder.SetAttributeQuantization(t, b);
    }
    encoder.SetEncodingMethod(options.draco_compression_level > 0
                                  ? draco::MESH_EDGEBREAKER_ENCODING
                                  : draco::MESH_SEQUENTIAL_ENCODING);
    draco::EncoderBuffer out;
    const draco::Status st = encoder.EncodeMeshToBuffer(dm, &out);
    if (!st.ok())
        return make_error(ErrorCode::Internal, "Draco encoder failed: " + st.error_msg_string());
    return std::vector<std::uint8_t>(
        reinterpret_cast<const std::uint8_t*>(out.data()),
        reinterpret_cast<const std::uint8_t*>(out.data()) + out.size());
}

}  // namespace meshpost::detail
