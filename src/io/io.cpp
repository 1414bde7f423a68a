// SPDX-License-Identifier: Apache-2.0
// read_scene / write_scene: the gzip layer, the choice of format (format_sniff.cpp's
// content test first, the extension second), dispatch to the per-format readers and
// writers, atomic output.
#include "meshpost/io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <functional>
#include <string>

#include "core/atomic_file.h"
#include "core/scene_graph.h"
#include "io/bytes/byte_source.h"
#include "io/bytes/gzip.h"
#include "io/bytes/output_sink.h"
#include "io/formats.h"
#include "io/x3d/vrml_parser.h"

namespace meshpost {

namespace {

bool is_simple(Format f) {
    return f == Format::Obj || f == Format::Ply || f == Format::Off || f == Format::Stl;
}

bool is_classic(Format f) { return f == Format::Vrml || f == Format::X3dv; }

// ReadOptions::on_shape for the readers that decode the whole file first.
Status deliver_shapes(Scene& scene, const ReadOptions& options) {
    if (!options.on_shape) return Ok{};
    for (std::uint32_t i = 0; i < scene.shapes.size(); ++i) {
        MESHPOST_TRY(options.on_shape(scene, i));
        if (!options.keep_shape_meshes) scene.shapes[i].mesh = Mesh{};
    }
    return Ok{};
}

// Every reader's scene passes the one graph check (scene.h), so that no later walk
// needs to defend itself.
Status check_read_graph(const Scene& scene, const std::string& name) {
    if (Status graph = detail::check_graph(scene); !graph) {
        Error e = std::move(graph).error();
        e.message = "scene graph: " + e.message;
        e.where = SourceLocation{name};
        return e;
    }
    return Ok{};
}

Result<Decoded> decode(std::span<const std::uint8_t> bytes, const std::string& name,
                       const std::filesystem::path& base_dir, const ReadOptions& options) {
    Decoded out;
    detail::ReadContext ctx{name, base_dir, &options, &out.diagnostics};
    std::vector<std::uint8_t> inflated;
    if (detail::is_gzip(bytes)) {
        MESHPOST_ASSIGN_OR_RETURN(inflated,
                                  detail::gunzip(bytes, options.limits.max_inflated_bytes, ctx));
        bytes = inflated;
        if (detail::is_gzip(bytes))
            return make_error(ErrorCode::Parse, "gzip inside gzip is not accepted", ctx.at());
    }
    Format format = options.format;
    if (format == Format::Auto)
        format = sniff_format(bytes.subspan(0, std::min<std::size_t>(bytes.size(), 4096)));
    if (format == Format::Auto && bytes.size() >= 84) {
        // Binary STL: an 80-byte header, a triangle count, 50 bytes per triangle.
        std::uint32_t n = 0;
        std::memcpy(&n, bytes.data() + 80, 4);
        if (84 + 50 * std::uint64_t(n) == bytes.size()) format = Format::Stl;
    }
    if (format == Format::Auto) format = format_from_extension(name);
    if (format == Format::Auto)
        return make_error(ErrorCode::Unsupported,
                          "cannot tell the format from the content or the extension", ctx.at());
    Result<Scene> scene = [&]() -> Result<Scene> {
        if (is_simple(format)) return detail::read_simple_mesh(bytes, format, ctx);
        switch (format) {
            case Format::Drc:
                return detail::read_drc(bytes, ctx);
            case Format::Gltf:
            case Format::Glb:
                return detail::read_gltf(bytes, ctx);
            case Format::Vrml:
            case Format::X3dv:
                return detail::read_vrml(bytes, format, ctx);
            case Format::X3d:
                return detail::read_x3d_xml(bytes, ctx);
            default:
                break;
        }
        return make_error(ErrorCode::Unsupported, "no reader for this format", ctx.at());
    }();
    if (!scene) return std::move(scene).error();
    out.scene = std::move(scene).value();
    out.scene.source_format = format;
    MESHPOST_TRY(check_read_graph(out.scene, name));
    if (!is_classic(format)) MESHPOST_TRY(deliver_shapes(out.scene, options));
    return out;
}

// The streaming path: the first bytes decide gzip and the format; VRML97 and X3D
// classic are parsed from the stream, everything else is read whole and decoded.
Result<Decoded> decode_stream(std::unique_ptr<detail::ByteSource> raw, const std::string& name,
                              const std::filesystem::path& base_dir, const ReadOptions& options) {
    constexpr std::size_t kHead = 4096;
    MESHPOST_ASSIGN_OR_RETURN(std::string head, detail::read_up_to(*raw, kHead));
    std::unique_ptr<detail::ByteSource> source = detail::prefixed_source(head, std::move(raw));
    auto head_bytes = [&] {
        return std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(head.data()),
                                             head.size());
    };
    if (detail::is_gzip(head_bytes())) {
        source = detail::gzip_source(std::move(source), options.limits.max_inflated_bytes, name);
        MESHPOST_ASSIGN_OR_RETURN(head, detail::read_up_to(*source, kHead));
        source = detail::prefixed_source(head, std::move(source));
        if (detail::is_gzip(head_bytes()))
            return make_error(ErrorCode::Parse, "gzip inside gzip is not accepted",
                              SourceLocation{name});
    }
    Format format = options.format;
    if (format == Format::Auto) format = sniff_format(head_bytes());
    if (!is_classic(format)) {
        // Read whole (the limits were applied while reading) and decode as before.
        MESHPOST_ASSIGN_OR_RETURN(const std::string rest,
                                  detail::read_all(*source, ~std::uint64_t{0}, name));
        return decode(std::span<const std::uint8_t>(
                          reinterpret_cast<const std::uint8_t*>(rest.data()), rest.size()),
                      name, base_dir, options);
    }
    Decoded out;
    const detail::ReadContext ctx{name, base_dir, &options, &out.diagnostics};
    MESHPOST_ASSIGN_OR_RETURN(out.scene, detail::parse_vrml_stream(*source, format, ctx));
    out.scene.source_format = format;
    MESHPOST_TRY(check_read_graph(out.scene, name));
    return out;
}

// A scene without geometry makes a GLB whose BIN chunk is empty; glTF wants no BIN
// chunk then (readers such as tinygltf refuse an empty one), so it is dropped.
void strip_empty_bin_chunk(std::vector<detail::EncodedFile>& files) {
    for (detail::EncodedFile& f : files) {
        std::vector<std::uint8_t>& b = f.bytes;
        if (!f.side_name.empty() || b.size() < 20 || std::memcmp(b.data(), "glTF", 4) != 0)
            continue;
        std::uint32_t json_len = 0;
        std::memcpy(&json_len, b.data() + 12, 4);
        const std::size_t bin_at = 20 + std::size_t(json_len);
        if (bin_at + 8 != b.size()) continue;
        std::uint32_t bin_len = 0;
        std::memcpy(&bin_len, b.data() + bin_at, 4);
        if (bin_len != 0 || std::memcmp(b.data() + bin_at + 4, "BIN\0", 4) != 0) continue;
        b.resize(bin_at);
        const std::uint32_t total = static_cast<std::uint32_t>(b.size());
        std::memcpy(b.data() + 8, &total, 4);
    }
}

// A glTF input's skins, animations and cameras, which other formats drop: one loss.
void report_gltf_only(const Scene& scene, Diagnostics& diagnostics) {
    if (std::string what = detail::gltf_only_content(scene); !what.empty())
        diagnostics.push_back({Diagnostic::Kind::Loss, std::move(what), {}});
}

Result<std::vector<detail::EncodedFile>> encode_files(const Scene& scene,
                                                      const WriteOptions& options,
                                                      const std::string& main_name,
                                                      Diagnostics& diagnostics) {
    const Format f = options.format;
    if (Status graph = detail::check_graph(scene); !graph) {
        Error e = std::move(graph).error();
        e.where = SourceLocation{main_name};
        return e;
    }
    if ((f == Format::Gltf || f == Format::Glb) && !detail::is_forest(scene)) {
        // V10: a DEF/USE doubling chain is small as a DAG but 2^N nodes as a forest.
        const std::uint64_t copies = detail::count_instances(scene).nodes;
        if (copies > detail::kMaxUnsharedNodes)
            return make_error(ErrorCode::LimitExceeded,
                              "glTF nodes have one parent each, and copying the scene's shared "
                              "(DEF/USE) nodes would make " +
                                  std::to_string(copies) + " nodes (limit " +
                                  std::to_string(detail::kMaxUnsharedNodes) +
                                  "); write VRML or X3D, which keep the sharing",
                              SourceLocation{main_name});
        diagnostics.push_back({Diagnostic::Kind::Note,
                               "nodes shared between parents (DEF/USE) are copied for glTF, which "
                               "allows one parent per node; meshes stay shared",
                               {}});
        auto files =
            detail::write_gltf(detail::to_forest(scene), f, options, main_name, diagnostics);
        if (files) strip_empty_bin_chunk(*files);
        return files;
    }
    if (f != Format::Gltf && f != Format::Glb) report_gltf_only(scene, diagnostics);
    if (is_simple(f)) return detail::write_simple_mesh(scene, f, options, main_name, diagnostics);
    switch (f) {
        case Format::Drc:
            return detail::write_drc(scene, options, main_name, diagnostics);
        case Format::Gltf:
        case Format::Glb: {
            auto files = detail::write_gltf(scene, f, options, main_name, diagnostics);
            if (files) strip_empty_bin_chunk(*files);
            return files;
        }
        case Format::Vrml:
        case Format::X3d:
        case Format::X3dv:
            return detail::write_vrml(scene, f, options, main_name, diagnostics);
        default:
            break;
    }
    return make_error(ErrorCode::Usage, "no output format given");
}

}  // namespace

Result<Decoded> read_scene(const std::filesystem::path& file, const ReadOptions& options) {
    if (file == "-") return read_scene_fd(0, "-", options);
    MESHPOST_ASSIGN_OR_RETURN(auto source,
                              detail::file_source(file, options.limits.max_input_bytes));
    return decode_stream(std::move(source), file.string(),
                         file.parent_path().empty() ? "." : file.parent_path(), options);
}

Result<Decoded> read_scene_fd(int fd, const std::string& name, const ReadOptions& options) {
    return decode_stream(detail::fd_source(fd, options.limits.max_input_bytes, name), name, {},
                         options);
}

Result<Decoded> read_scene(std::span<const std::uint8_t> bytes, const std::string& name,
                           const ReadOptions& options) {
    if (bytes.size() > options.limits.max_input_bytes)
        return make_error(ErrorCode::LimitExceeded,
                          "input is " + std::to_string(bytes.size()) +
                              " bytes, over the limit of " +
                              std::to_string(options.limits.max_input_bytes) +
                              " (raise it with --max-input-bytes)",
                          SourceLocation{name});
    return decode(bytes, name, {}, options);
}

Result<std::vector<std::uint8_t>> encode_scene(const Scene& scene, const WriteOptions& options,
                                               Diagnostics& diagnostics) {
    WriteOptions o = options;
    if (o.format == Format::Gltf) o.format = Format::Glb;  // one file: embed the buffer
    MESHPOST_ASSIGN_OR_RETURN(auto files, encode_files(scene, o, "-", diagnostics));
    for (auto& f : files)
        if (f.side_name.empty()) return std::move(f.bytes);
    return make_error(ErrorCode::Internal, "writer produced no main file");
}

Result<Diagnostics> write_scene(const Scene& scene, const std::filesystem::path& given,
                                const WriteOptions& options) {
    WriteOptions o = options;
    if (o.format == Format::Auto) o.format = format_from_extension(given.string());
    // A .gltf through a symbolic link: its .bin and images go beside the file the
    // link names, under that file's name, so that its URIs resolve.
    const std::filesystem::path file =
        o.format == Format::Gltf ? detail::followed_links(given) : given;
    if (o.format == Format::Auto)
        return make_error(ErrorCode::Usage, "cannot tell the output format from the extension",
                          SourceLocation{file.string()});
    Diagnostics diagnostics;
    const bool gzip_name = detail::gzip_file_name(file.filename().string());
    if ((o.format == Format::Vrml || o.format == Format::X3d || o.format == Format::X3dv ||
         o.format == Format::Obj || o.format == Format::Ply || o.format == Format::Stl ||
         o.format == Format::Off) &&
        !gzip_name) {
        // Text, OBJ, PLY, STL and OFF stream into the file through a 1 MiB buffer, never
        // whole in memory.
        if (Status graph = detail::check_graph(scene); !graph) {
            Error e = std::move(graph).error();
            e.where = SourceLocation{file.filename().string()};
            return e;
        }
        report_gltf_only(scene, diagnostics);
        MESHPOST_ASSIGN_OR_RETURN(auto out, detail::AtomicOutput::open(file));
        detail::FdSink sink(out.fd());
        const bool mesh_format = o.format == Format::Obj || o.format == Format::Ply ||
                                 o.format == Format::Stl || o.format == Format::Off;
        MESHPOST_TRY(mesh_format ? detail::write_simple_mesh_to(
                                       scene, o.format, file.filename().string(), diagnostics, sink)
                                 : detail::write_vrml_to(scene, o.format, o, diagnostics, sink));
        if (!sink.flush())
            return make_error(ErrorCode::Io, std::string("write failed: ") + std::strerror(errno),
                              SourceLocation{file.string()});
        MESHPOST_TRY(out.commit());
        return diagnostics;
    }
    MESHPOST_ASSIGN_OR_RETURN(auto files,
                              encode_files(scene, o, file.filename().string(), diagnostics));
    std::vector<detail::PendingFile> pending;
    const detail::EncodedFile* main = nullptr;
    for (const auto& f : files) {
        if (f.side_name.empty()) {
            main = &f;
            continue;
        }
        pending.push_back({file.parent_path() / f.side_name, f.bytes});
    }
    if (!main) return make_error(ErrorCode::Internal, "writer produced no main file");
    // A gzip name (.wrz, .wrl.gz, .x3dz, .x3dvz, .x3dv.gz) gets a gzip stream.
    std::vector<std::uint8_t> gzipped;
    if (gzip_name) gzipped = detail::gzip_bytes(main->bytes);
    pending.push_back({file, gzipped.empty() ? std::span<const std::uint8_t>(main->bytes)
                                             : std::span<const std::uint8_t>(gzipped)});
    MESHPOST_TRY(detail::write_files_atomically(pending));
    return diagnostics;
}

}  // namespace meshpost
