// SPDX-License-Identifier: Apache-2.0
// Internal: the per-format readers and writers behind read_scene/write_scene.
// One file per format and direction (src/io/<format>_reader.cpp, _writer.cpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "meshpost/io.h"

namespace meshpost::detail {

/// What every reader gets besides the bytes.
struct ReadContext {
    std::string name;                ///< file name for messages ("-" for stdin)
    std::filesystem::path base_dir;  ///< where relative URIs resolve ("" = none allowed)
    const ReadOptions* options = nullptr;
    Diagnostics* diagnostics = nullptr;

    SourceLocation at(std::uint32_t line = 0, std::uint32_t column = 0) const {
        return SourceLocation{name, line, column, 0, false};
    }
    SourceLocation at_byte(std::uint64_t offset) const {
        return SourceLocation{name, 0, 0, offset, true};
    }
    void report(Diagnostic::Kind kind, std::string message, SourceLocation where = {}) const {
        if (where.file.empty()) where.file = name;
        if (diagnostics)
            diagnostics->push_back(Diagnostic{kind, std::move(message), std::move(where)});
    }
};

/// One output file: `suffix` is "" for the main file, else a file name placed
/// beside it (e.g. "scene.bin" for a .gltf).
struct EncodedFile {
    std::string side_name;
    std::vector<std::uint8_t> bytes;
};

// Simple mesh formats (src/io/mesh_formats.cpp; Draco's and OpenMesh's codecs).
Result<Scene> read_simple_mesh(std::span<const std::uint8_t> bytes, Format format,
                               const ReadContext& ctx);
Result<std::vector<EncodedFile>> write_simple_mesh(const Scene& scene, Format format,
                                                   const WriteOptions& options,
                                                   const std::string& main_name,
                                                   Diagnostics& diagnostics);

// Raw Draco (src/io/drc_reader.cpp, drc_writer.cpp).
Result<Scene> read_drc(std::span<const std::uint8_t> bytes, const ReadContext& ctx);
Result<std::vector<EncodedFile>> write_drc(const Scene& scene, const WriteOptions& options,
                                           const std::string& main_name, Diagnostics& diagnostics);

// glTF 2.0 and GLB, with KHR_draco_mesh_compression (src/io/gltf_reader.cpp, gltf_writer.cpp).
Result<Scene> read_gltf(std::span<const std::uint8_t> bytes, const ReadContext& ctx);
/// What a glTF input carried that only glTF/GLB output keeps (skins, animations and
/// cameras, in Scene::extras_json and Node::extras_json), as one loss message for
/// a writer of another format; "" when there is none.
std::string gltf_only_content(const Scene& scene);
Result<std::vector<EncodedFile>> write_gltf(const Scene& scene, Format format,
                                            const WriteOptions& options,
                                            const std::string& main_name, Diagnostics& diagnostics);

// VRML97 / X3D classic (src/io/vrml_reader.cpp) and X3D XML (src/io/x3d_xml_reader.cpp).
Result<Scene> read_vrml(std::span<const std::uint8_t> bytes, Format format, const ReadContext& ctx);
Result<Scene> read_x3d_xml(std::span<const std::uint8_t> bytes, const ReadContext& ctx);
Result<std::vector<EncodedFile>> write_vrml(const Scene& scene, Format format,
                                            const WriteOptions& options,
                                            const std::string& main_name, Diagnostics& diagnostics);

class OutputSink;
/// write_vrml into a sink (io/bytes/output_sink.h): the text streams through its
/// buffer. The caller flushes the sink and checks it.
Status write_vrml_to(const Scene& scene, Format format, const WriteOptions& options,
                     Diagnostics& diagnostics, OutputSink& out);

/// OBJ, PLY, STL or OFF into a sink: the bytes write_simple_mesh gives for the format.
/// The caller flushes the sink and checks it.
Status write_simple_mesh_to(const Scene& scene, Format format, const std::string& main_name,
                            Diagnostics& diagnostics, OutputSink& out);

/// A shape's name from its input file: the file name without its extension, and
/// without a ".gz" before that ("k.ply.gz" -> "k"; src/io/format_sniff.cpp); "" for
/// standard input ("-").
std::string name_stem(const std::string& file);

/// Inflates a gzip stream (all members) with a cap on the output (src/io/gzip.cpp).
Result<std::vector<std::uint8_t>> gunzip(std::span<const std::uint8_t> bytes,
                                         std::uint64_t max_output, const ReadContext& ctx);
bool is_gzip(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace meshpost::detail
