// SPDX-License-Identifier: Apache-2.0
#include "cli/job.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "cli/cli.h"
#include "cli/formats.h"
#include "cli/inputs.h"
#include "cli/progress.h"
#include "cli/read_files.h"
#include "cli/report.h"
#include "io/bytes/gzip.h"
#include "io/x3d/routes.h"
#include "io/x3d/url_rebase.h"

namespace fs = std::filesystem;

namespace meshpost::cli {
namespace {

// A .gltf's size is that of its files: the JSON (`json_bytes`) and the .bin and
// images it names beside it (the summary said 8.3 kB for 466 kB written).
std::uint64_t gltf_files_size(const std::string& gltf, std::uint64_t json_bytes) {
    std::ifstream in(gltf, std::ios::binary);
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (!j.is_object()) return json_bytes;
    std::uint64_t total = json_bytes;
    std::set<std::string> counted;
    for (const char* key : {"buffers", "images"}) {
        const auto list = j.find(key);
        if (list == j.end() || !list->is_array()) continue;
        for (const auto& item : *list) {
            const auto uri = item.is_object() ? item.find("uri") : item.end();
            if (uri == item.end() || !uri->is_string()) continue;
            const std::string name = uri->get<std::string>();
            if (name.find(':') != std::string::npos || name.find('/') != std::string::npos ||
                !counted.insert(name).second)
                continue;  // data: URIs are in the JSON; only plain names beside it
            std::error_code ec;
            const auto n = fs::file_size(fs::path(gltf).parent_path() / name, ec);
            if (!ec) total += n;
        }
    }
    return total;
}

// A .gltf's size is its JSON and the files its buffers and images name (data:
// URIs are inside the JSON already); the review found only the JSON counted.
std::uint64_t gltf_resource_bytes(const std::string& input) {
    std::uint64_t total = 0;
    for (const ExternalFile& e : gltf_external_files(input)) {
        std::error_code ec;
        const auto size = fs::file_size(e.path, ec);
        if (!ec) total += size;
    }
    return total;
}

// --keep-creases with --uniform or --paper cuts creases at the crease angle (the
// option's, else the shape's creaseAngle, else 180 degrees) and at the seams of
// per-corner normals. At 180 degrees no dihedral angle is above it, so without such
// seams in any shape it does nothing: a warning that says so (the review found it
// silent). The default rules cut creases at --feature-angle anyway.
std::optional<Diagnostic> keep_creases_does_nothing(const RefineOptions& ro, const Scene& scene) {
    if (!ro.keep_creases || !(ro.uniform || ro.rules == RefineRules::Paper)) return std::nullopt;
    constexpr float kStraight = 3.14159f;  // 180 degrees, give or take float rounding
    std::size_t triangle_shapes = 0;
    for (const Shape& s : scene.shapes) {
        if (s.mode != PrimitiveMode::Triangles || s.mesh.face_count() == 0) continue;
        ++triangle_shapes;
        if (options_for_shape(ro, s).crease_angle < kStraight) return std::nullopt;
        for (const AttributeChannel& a : s.mesh.attributes)
            if (a.kind == AttributeKind::Normal && a.binding == Binding::PerCorner)
                return std::nullopt;
    }
    if (triangle_shapes == 0) return std::nullopt;
    const std::string rules = ro.uniform ? "--uniform" : "--paper";
    return Diagnostic{Diagnostic::Kind::Warning,
                      "--keep-creases does nothing here: with " + rules +
                          " it cuts creases where faces meet at more than the crease angle, "
                          "which is 180 degrees (no --crease-angle, and the input gives no "
                          "creaseAngle), and at seams of per-corner normals, which the input "
                          "has none of; give --crease-angle DEG (e.g. 40)",
                      {}};
}

}  // namespace

void reword_for_command(Error& e, const std::string& command) {
    static constexpr std::string_view kRefine = ": nothing to refine";
    if (command == "refine" || !e.message.ends_with(kRefine)) return;
    std::string why;
    if (command == "convert")
        why = "convert writes meshes with faces; point clouds are not converted";
    else if (command == "render")
        why = "render draws triangles and there are none";
    else if (command == "compare")
        why = "compare measures distances between surfaces and there are none";
    else if (command == "info")
        why = "meshpost reads meshes with faces only";
    else if (command == "quality-check")
        why =
            "quality-check compares a refined mesh's surface with its input's, so both "
            "need triangles (faces), and a point cloud has none";
    else
        why = command + " needs triangles and there are none";
    e.message.replace(e.message.size() - kRefine.size(), kRefine.size(), ": " + why);
}

int exit_code_for(const Error& e, bool writing) {
    switch (e.code) {
        case ErrorCode::Io:
            return writing ? kExitOutput : kExitInput;
        case ErrorCode::Parse:
        case ErrorCode::InvalidMesh:
            return kExitInput;
        case ErrorCode::Unsupported:
            return kExitUnsupported;
        case ErrorCode::LimitExceeded:
            return kExitLimit;
        case ErrorCode::Usage:
            return kExitUsage;
        case ErrorCode::Internal:
            return kExitInternal;
    }
    return kExitInternal;
}

std::string error_label(const FileResult& r) {
    if (r.strict_refusal) return "STRICT";
    return r.error ? to_string(r.error->code) : "INTERNAL";
}

std::string error_text(const FileResult& r) {
    if (!r.error) return r.input + ": error: failed";  // a failed job carries its error
    if (!r.strict_refusal) return r.error->to_string();
    const std::string where = r.error->where.to_string();
    return (where.empty() ? "" : where + ": ") + "error[" + error_label(r) +
           "]: " + r.error->message;
}

FileResult process(const JobOptions& o, const std::string& input, const std::string& output,
                   unsigned shape_threads, Progress* level_progress, const ReadFiles* read_files) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    FileResult r;
    r.input = input;
    r.output = output;
    auto fail = [&](Error e, bool writing) {
        if (e.where.file.empty()) e.where.file = writing ? output : input;
        r.exit_code = exit_code_for(e, writing);
        r.error = std::move(e);
        r.seconds = std::chrono::duration<double>(clock::now() - t0).count();
        return r;
    };
    // --strict refusing a diagnostic: not a read or write failure of its own, so its
    // own label and exit code (the Error keeps the code of what the kind means).
    auto strict_fail = [&](const Diagnostic& d, bool writing) {
        fail(
            make_error(d.kind == Diagnostic::Kind::Loss ? ErrorCode::Unsupported : ErrorCode::Parse,
                       std::string("--strict refuses this ") + kind_name(d.kind) + ": " + d.message,
                       d.where),
            writing);
        r.strict_refusal = true;
        r.exit_code = kExitStrict;
        return r;
    };
    ReadOptions ro = o.read_options;
    ro.format = parse_format(o.input_format);
    Result<Decoded> decoded = [&]() -> Result<Decoded> {
        // "-" is stdin, streamed (VRML/X3D classic shape by shape) and counted.
        if (input != "-" && level_progress) {
            std::error_code ec;
            const auto size = fs::file_size(input, ec);
            level_progress->phase("reading " + input, ec ? 0 : size);
        }
        return read_input(input, ro, &r.input_bytes);
    }();
    if (decoded && input != "-" && format_from_extension(input) == Format::Gltf)
        r.input_bytes += gltf_resource_bytes(input);
    if (!decoded) {
        Error e = std::move(decoded).error();
        reword_for_command(e, o.refine ? "refine" : "convert");
        return fail(std::move(e), false);
    }
    const auto t1 = clock::now();
    r.read_seconds = std::chrono::duration<double>(t1 - t0).count();
    Scene scene = std::move(decoded->scene);
    r.diagnostics = std::move(decoded->diagnostics);
    // Every message names its file (also in a parallel batch).
    // Writers name the output by its file name only: the whole path, so that two
    // outputs of a batch with the same name are told apart.
    const std::string output_name = fs::path(output).filename().string();
    auto name_file = [&](Diagnostics& ds) {
        for (Diagnostic& d : ds) {
            if (d.where.file.empty())
                d.where.file = input == "-" ? "stdin" : input;
            else if (output != "-" && d.where.file == output_name)
                d.where.file = output;
        }
    };
    name_file(r.diagnostics);
    if (input == "-") {
        // Not a name: the stream had none (readers name a file's shape and node by it).
        for (Shape& s : scene.shapes)
            if (s.name == "-") s.name.clear();
        for (Node& n : scene.nodes)
            if (n.name == "-") n.name.clear();
    }
    r.shapes = scene.shapes.size();
    for (const Shape& s : scene.shapes) {
        r.shape_names.push_back(s.name);
        if (s.mode == PrimitiveMode::Triangles) r.faces_in += s.mesh.face_count();
        r.vertices_in += s.mesh.vertex_count();
        if (s.mesh.face_count() > ro.limits.max_faces)
            return fail(
                make_error(ErrorCode::LimitExceeded,
                           "shape \"" + s.name + "\" has " + std::to_string(s.mesh.face_count()) +
                               " faces, over the limit of " + std::to_string(ro.limits.max_faces) +
                               " (raise it with --max-faces)"),
                false);
        if (s.mesh.vertex_count() > ro.limits.max_vertices)
            return fail(
                make_error(ErrorCode::LimitExceeded, "shape \"" + s.name + "\" has " +
                                                         std::to_string(s.mesh.vertex_count()) +
                                                         " vertices, over the limit of " +
                                                         std::to_string(ro.limits.max_vertices) +
                                                         " (raise it with --max-vertices)"),
                false);
    }
    if (o.weld) {
        for (Shape& s : scene.shapes) {
            if (s.mode != PrimitiveMode::Triangles) continue;
            auto w = weld_vertices(s.mesh, *o.weld);
            if (!w) return fail(std::move(w).error(), false);
            if (w->vertices_after == w->vertices_before) continue;
            char eps[32];
            std::snprintf(eps, sizeof eps, "%g", *o.weld);
            std::string what = std::string("--weld ") + eps + ": shape \"" + s.name +
                               "\": " + std::to_string(w->vertices_before) + " -> " +
                               std::to_string(w->vertices_after) + " vertices";
            if (w->faces_dropped > 0)
                what += ", " + std::to_string(w->faces_dropped) + " faces that collapsed dropped";
            r.diagnostics.push_back({Diagnostic::Kind::Repair, what, SourceLocation{input}});
        }
    }
    if (o.refine && o.refine_options.uniform) {
        // Uniform refinement makes 4^L times the faces: refuse before computing.
        const std::size_t limit = o.refine_options.max_output_faces;
        for (const Shape& s : scene.shapes) {
            if (s.mode != PrimitiveMode::Triangles) continue;
            std::size_t faces = s.mesh.face_count();
            for (int level = 1; level <= o.refine_options.levels; ++level) {
                if (faces > limit / 4) {
                    return fail(
                        make_error(ErrorCode::LimitExceeded,
                                   "shape \"" + s.name + "\": --uniform level " +
                                       std::to_string(level) + " would make " +
                                       std::to_string(faces * 4) + " faces, over the limit of " +
                                       std::to_string(limit) +
                                       " (raise it with --max-output-faces)"),
                        false);
                }
                faces *= 4;
            }
        }
    }
    if (o.refine)
        if (auto w = keep_creases_does_nothing(o.refine_options, scene)) {
            w->where.file = input == "-" ? "stdin" : input;
            r.diagnostics.push_back(std::move(*w));
        }
    if (o.refine) {
        r.restore = restore_scene(scene, o.restore, input, r.diagnostics);
        RefineOptions ro_levels = o.refine_options;
        if (level_progress) {
            std::size_t triangle_shapes = 0;
            for (const Shape& s : scene.shapes)
                triangle_shapes += s.mode == PrimitiveMode::Triangles;
            level_progress->add_total(triangle_shapes * std::size_t(std::max(0, ro_levels.levels)));
            ro_levels.on_level = [level_progress](int) { level_progress->tick(); };
            level_progress->phase("", 0);
        }
        auto refined = refine(scene, ro_levels, shape_threads);
        if (!refined) return fail(std::move(refined).error(), false);
        scene = std::move(refined->scene);
        r.shape_reports = std::move(refined->shapes);
        {
            // A CoordinateInterpolator routed to a refined Coordinate (issue 20).
            std::vector<bool> changed(scene.shapes.size(), false);
            for (const ShapeRefineReport& sr : r.shape_reports)
                if (sr.shape < changed.size())
                    changed[sr.shape] = sr.refined && sr.vertices_out != sr.vertices_in;
            detail::warn_routes_into_changed_coordinates(scene, changed, r.diagnostics);
        }
        for (auto& sr : r.shape_reports)
            for (auto& d : sr.stats.diagnostics) {
                if (d.where.file.empty()) d.where.file = input;
                r.diagnostics.push_back(d);
            }
    }
    const auto t2 = clock::now();
    r.refine_seconds = std::chrono::duration<double>(t2 - t1).count();
    for (const Shape& s : scene.shapes) {
        if (s.mode == PrimitiveMode::Triangles) r.faces_out += s.mesh.face_count();
        r.vertices_out += s.mesh.vertex_count();
    }
    if (o.strict) {
        for (const Diagnostic& d : r.diagnostics) {
            if (d.kind == Diagnostic::Kind::Note) continue;
            return strict_fail(d, false);
        }
    }
    WriteOptions wo = o.write_options;
    wo.format = parse_format(o.format);
    const Format out_format = wo.format != Format::Auto ? wo.format : format_from_extension(output);
    {
        // Options that do nothing for this output: a warning naming both.
        const bool gltf = out_format == Format::Glb || out_format == Format::Gltf;
        const std::string out_name = output == "-" ? "stdout" : output;
        const std::string fmt = to_string(out_format);
        if (wo.draco && !gltf && out_format != Format::Drc)
            r.diagnostics.push_back(
                {Diagnostic::Kind::Warning,
                 "--draco has no effect on " + fmt + " output (it compresses glb and gltf)",
                 SourceLocation{out_name}});
        if (!o.quantization_given.empty() && !(out_format == Format::Drc || (gltf && wo.draco))) {
            // --qp ... quantize; --cl is Draco's compression level: both need a Draco encoder.
            std::string names;
            bool level = false;
            for (const std::string& n : o.quantization_given) {
                names += (names.empty() ? "" : ", ") + n;
                level = level || n == "--cl";
            }
            const bool several = o.quantization_given.size() > 1;
            r.diagnostics.push_back(
                {Diagnostic::Kind::Warning,
                 names + (several ? " have" : " has") + " no effect on " + fmt +
                     " output (only drc, and glb/gltf with --draco, are Draco-encoded" +
                     (level ? "; --cl is the Draco encoder's compression level" : "") + ")",
                 SourceLocation{out_name}});
        }
        if (!wo.add_normals && !gltf)
            r.diagnostics.push_back(
                {Diagnostic::Kind::Warning,
                 "--no-normals has no effect on " + fmt +
                     " output (only the glb/gltf writer computes normals a mesh lacks; the " + fmt +
                     " writer never adds them)",
                 SourceLocation{out_name}});
    }
    // Relative URLs of a VRML/X3D output resolve from its own directory (issue 20).
    if (out_format == Format::Vrml || out_format == Format::X3dv || out_format == Format::X3d) {
        detail::rebase_urls(scene, input, output, r.diagnostics);
        name_file(r.diagnostics);  // its warnings speak of the input's URLs
    }
    if (read_files && !read_files->empty()) {
        // The images a .gltf writes beside it are named after the scene's textures.
        const std::string clash =
            side_file_clash(side_files(output, out_format, &scene), output, *read_files);
        if (!clash.empty())
            return fail(make_error(ErrorCode::Usage,
                                   clash +
                                       "; writing it would replace it: give --overwrite to "
                                       "do so, or " +
                                       (o.out_dir.empty() ? "another -o" : "another --out-dir")),
                        true);
    }
    if (level_progress) level_progress->phase("writing " + output, 0);
    if (output == "-") {
        Diagnostics wd;
        auto bytes = encode_scene(scene, wo, wd);
        if (!bytes) return fail(std::move(bytes).error(), true);
        if (is_gzip_name(o.format)) *bytes = detail::gzip_bytes(*bytes);
        r.output_bytes = bytes->size();
        r.stdout_bytes = std::move(bytes).value();
        name_file(wd);
        r.diagnostics.insert(r.diagnostics.end(), wd.begin(), wd.end());
    } else {
        auto wd = write_scene(scene, fs::path(output), wo);
        if (!wd) return fail(std::move(wd).error(), true);
        name_file(*wd);
        r.diagnostics.insert(r.diagnostics.end(), wd->begin(), wd->end());
        std::error_code ec;
        const auto size = fs::file_size(output, ec);
        if (!ec) r.output_bytes = size;
        if (!ec && out_format == Format::Gltf && !is_gzip_name(output))
            r.output_bytes = gltf_files_size(output, size);
    }
    if (o.strict) {
        for (const Diagnostic& d : r.diagnostics)
            if (d.kind == Diagnostic::Kind::Loss) {
                if (output != "-") fs::remove(output);
                return strict_fail(d, true);
            }
    }
    r.write_seconds = std::chrono::duration<double>(clock::now() - t2).count();
    r.ok = true;
    r.seconds = std::chrono::duration<double>(clock::now() - t0).count();
    return r;
}

}  // namespace meshpost::cli
