// SPDX-License-Identifier: Apache-2.0
// The single-mesh formats: OBJ, PLY and STL read by our own readers
// (obj_reader.cpp, ply_reader.cpp, stl_reader.cpp: the meshes Draco's decoders gave,
// without a decoder process); OBJ, PLY and STL written straight from the mesh
// arrays, byte for byte what Draco's encoders wrote; OFF read and written by our
// own code too (off_reader.cpp, off_writer.cpp: OpenMesh's former results).

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "core/channel.h"
#include "core/result_guard.h"
#include "core/scene_graph.h"
#include "io/bytes/output_sink.h"
#include "io/draco/draco_convert.h"
#include "io/formats.h"
#include "io/mesh_formats/readers.h"

namespace meshpost::detail {
namespace {

// printf("%f", v) for a float, into buf (at least 64 bytes); returns the end. A
// float times 10^6 is exact in a double (24 + 20 bits), so rounding that product
// to the nearest integer, ties to even, is printf's own rounding of the exact
// value; very large values, NaN and infinities go through std::to_chars, which
// prints what printf does.
char* format_f6(char* buf, float v) {
    const double scaled = std::fabs(static_cast<double>(v)) * 1e6;
    if (!(scaled < 9.0e18)) {
        return std::to_chars(buf, buf + 64, static_cast<double>(v), std::chars_format::fixed, 6)
            .ptr;
    }
    auto m = static_cast<std::uint64_t>(std::nearbyint(scaled));
    char* p = buf;
    if (std::signbit(v)) *p++ = '-';
    p = std::to_chars(p, buf + 64, m / 1000000).ptr;
    *p++ = '.';
    std::uint64_t frac = m % 1000000;
    for (int k = 5; k >= 0; --k) {
        p[k] = static_cast<char>('0' + frac % 10);
        frac /= 10;
    }
    return p + 6;
}

// OBJ output prints floats as "%f" does (6 decimals, Draco's OBJ encoder): say
// how many coordinates that changes, so that nobody expects a lossless OBJ.
void report_obj_rounding(const Mesh& mesh, const std::string& main_name, Diagnostics& diagnostics) {
    std::size_t changed = 0;
    char buf[64];
    for (const Vec3f& p : mesh.positions)
        for (const float v : {p.x, p.y, p.z}) {
            float back = 0;
            const auto r = std::from_chars(buf, format_f6(buf, v), back);
            if (r.ec != std::errc() || back != v) ++changed;
        }
    if (changed > 0)
        diagnostics.push_back(Diagnostic{
            Diagnostic::Kind::Loss,
            "OBJ output: positions are written with 6 decimal places; " + std::to_string(changed) +
                " position coordinate" + (changed == 1 ? " is" : "s are") +
                " rounded (PLY, STL, OFF and glTF keep them exactly)",
            {main_name}});
}

// The first channel of a kind that Draco's encoders would take (GetNamedAttribute:
// the first attribute of the type; mesh_to_draco skips empty channels).
const AttributeChannel* first_channel(const Mesh& mesh, AttributeKind kind, int components) {
    for (const AttributeChannel& ch : mesh.attributes)
        if (ch.kind == kind && ch.components == components && ch.value_count() > 0) return &ch;
    return nullptr;
}

// OBJ, byte for byte what mesh_to_draco + draco::ObjEncoder (1.5.5) wrote: every
// position ("v %f %f %f"), every value of the first 2-component texture
// coordinate channel ("vt %f %f") and of the first 3-component normal channel
// ("vn %f %f %f") in their table order, then one "f" line per triangle with
// 1-based v[/vt][/vn] indices (Draco's value indices are our table indices). Streams
// through `out`; nothing is held but the mesh. One deliberate difference: Draco
// printed each number into a 20-byte buffer and so cut off a "%f" longer than 19
// characters (|x| >= 1e11; 1e20 came out as 1e18); we write the whole number.
Status write_obj(const Mesh& mesh, const std::string& main_name, OutputSink& out) {
    char buf[64];
    auto f6 = [&](float v) { out.append(buf, static_cast<std::size_t>(format_f6(buf, v) - buf)); };
    MESHPOST_TRY(validate(mesh));
    if (mesh.positions.empty())  // as Draco's encoder refused it
        return make_error(ErrorCode::Internal, "OBJ encoder failed: the mesh has no positions",
                          SourceLocation{main_name});
    const AttributeChannel* tex = first_channel(mesh, AttributeKind::TexCoord, 2);
    const AttributeChannel* nrm = first_channel(mesh, AttributeKind::Normal, 3);
    for (const Vec3f& p : mesh.positions) {
        out.append("v ", 2);
        f6(p.x);
        out.push_back(' ');
        f6(p.y);
        out.push_back(' ');
        f6(p.z);
        out.push_back('\n');
    }
    if (tex != nullptr)
        for (std::size_t i = 0; i < tex->value_count(); ++i) {
            out.append("vt ", 3);
            f6(tex->values[2 * i]);
            out.push_back(' ');
            f6(tex->values[2 * i + 1]);
            out.push_back('\n');
        }
    if (nrm != nullptr)
        for (std::size_t i = 0; i < nrm->value_count(); ++i) {
            out.append("vn ", 3);
            f6(nrm->values[3 * i]);
            out.push_back(' ');
            f6(nrm->values[3 * i + 1]);
            out.push_back(' ');
            f6(nrm->values[3 * i + 2]);
            out.push_back('\n');
        }
    const std::size_t corners = mesh.indices.size() / 3 * 3;
    for (std::size_t c = 0; c < corners; ++c) {
        if (c % 3 == 0) out.push_back('f');
        out.push_back(' ');
        out.number(static_cast<std::int32_t>(mesh.indices[c] + 1));
        if (tex != nullptr || nrm != nullptr) {
            out.push_back('/');
            if (tex != nullptr)
                out.number(static_cast<std::int32_t>(detail::value_index(mesh, *tex, c) + 1));
            if (nrm != nullptr) {
                out.push_back('/');
                out.number(static_cast<std::int32_t>(detail::value_index(mesh, *nrm, c) + 1));
            }
        }
        if (c % 3 == 2) out.push_back('\n');
    }
    return Ok{};
}

// The points mesh_to_draco (default options: unreferenced vertices kept) gives a
// mesh whose point channels are not all per vertex -- split_points, the one split
// (io/draco/draco_convert.h) -- with the value index of each of `channels` per point.
// Draco's encoders wrote these points.
struct DracoPoints {
    std::vector<std::uint32_t> vertex;  // point -> vertex
    std::vector<std::uint32_t> value;   // point -> channels.size() value indices
    std::vector<std::uint32_t> corner;  // corner -> point
};

DracoPoints draco_points(const Mesh& mesh, std::span<const AttributeChannel* const> channels,
                         std::span<const std::vector<std::uint32_t>> canon = {}) {
    PointSplit split = split_points(mesh, channels, /*keep_unreferenced_vertices=*/true, canon);
    return {std::move(split.point_vertex), std::move(split.point_idx),
            std::move(split.corner_point)};
}

// The first colour channel of 3 or 4 components, or null.
const AttributeChannel* ply_color(const Mesh& mesh) {
    for (const AttributeChannel& ch : mesh.attributes)
        if (ch.kind == AttributeKind::Color && (ch.components == 3 || ch.components == 4) &&
            ch.value_count() > 0)
            return &ch;
    return nullptr;
}

std::uint8_t to_u8(float v) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

// The value numbering of a point channel of the PLY writer by the bytes it writes
// (normals: the float bits; colours: the 8-bit components), or empty for a per-vertex
// channel (its points are the vertices'). Two corners of a vertex whose values are
// written alike share one point: two identical points would read back as a duplicate
// vertex, which the PLY reader reports as a repair, where a seam's points differ.
// Each value's first copy (canon[i] <= i, a value index that the writer writes).
std::vector<std::uint32_t> written_value_numbers(const AttributeChannel& ch, bool as_u8) {
    std::vector<std::uint32_t> canon;
    if (ch.binding == Binding::PerVertex) return canon;
    std::uint32_t distinct = 0;
    if (!as_u8) {
        distinct = number_equal_floats(ch.values.data(), ch.value_count(), ch.components, canon);
    } else {
        std::vector<float> bytes(ch.values.size());
        for (std::size_t i = 0; i < bytes.size(); ++i)
            bytes[i] = static_cast<float>(to_u8(ch.values[i]));
        distinct = number_equal_floats(bytes.data(), ch.value_count(), ch.components, canon);
    }
    std::vector<std::uint32_t> first(distinct, kInvalidIndex);
    for (std::uint32_t i = 0; i < canon.size(); ++i) {
        if (first[canon[i]] == kInvalidIndex) first[canon[i]] = i;
        canon[i] = first[canon[i]];
    }
    return canon;
}

// How many colour components the PLY writer's 8 bits change (value * 255 not whole).
std::size_t colors_rounded_by_ply(const Mesh& mesh) {
    const AttributeChannel* col = ply_color(mesh);
    if (col == nullptr) return 0;
    std::size_t n = 0;
    for (const float v : col->values) n += static_cast<float>(to_u8(v)) / 255.0f != v ? 1 : 0;
    return n;
}

// PLY, binary little-endian, as draco::PlyEncoder writes it: per point float x y z,
// nx ny nz for the first 3-component normal channel, uchar red green blue (alpha) for
// the first colour channel (8 bits, what readers expect: Draco's PLY decoder refuses the
// float colours its own encoder writes; other values are rounded, with a warning); per face "3" and
// three int point indices, then the first 2-component texture coordinates as a per-corner list "6
// u0 v0 u1 v1 u2 v2" (the face property MeshLab and Draco's encoder call texcoord, so seams need no
// split points). When the normal and colour channels are per vertex (the usual case, and every
// refined mesh without seams) the points are the vertices and nothing is copied. Otherwise a
// vertex gets one point per distinct (normal, colour) it writes: where the per-corner values
// repeat under other indices (or round to the same 8-bit colour) Draco's encoder wrote identical
// points, which read back as a duplicate vertex (a repair); ours reads back with none.
// How many of the points write_ply writes (point p: vertex point_vertex(p), normal
// value normal(p), colour value colour(p)) equal an earlier one in every byte: points
// of distinct vertices that coincide (flattened instances that overlap, a mesh with a
// crack). A PLY reader merges them (ours reports it), so PLY cannot keep them apart.
template <class Vertex, class Normal, class Colour>
std::size_t coincident_points(const Mesh& mesh, std::size_t npoints, const AttributeChannel* nrm,
                              const AttributeChannel* col, Vertex vertex, Normal normal,
                              Colour colour) {
    std::vector<std::uint32_t> canon;
    const std::uint32_t distinct = number_equal_floats(
        reinterpret_cast<const float*>(mesh.positions.data()), mesh.positions.size(), 3, canon);
    if (distinct == mesh.positions.size()) return 0;  // no two vertices coincide
    const std::size_t nn = nrm != nullptr ? 3 : 0;
    const std::size_t nc = col != nullptr ? col->components : 0;
    const std::size_t row = 3 + nn + nc;
    std::vector<float> rows(npoints * row);
    for (std::size_t p = 0; p < npoints; ++p) {
        float* r = rows.data() + p * row;
        std::memcpy(r, &mesh.positions[vertex(p)], sizeof(Vec3f));
        if (nn > 0) std::memcpy(r + 3, &nrm->values[3 * std::size_t{normal(p)}], 3 * sizeof(float));
        for (std::size_t j = 0; j < nc; ++j)
            r[3 + nn + j] = static_cast<float>(to_u8(col->values[nc * colour(p) + j]));
    }
    return npoints - number_equal_floats(rows.data(), npoints, static_cast<int>(row), canon);
}

Status write_ply(const Mesh& mesh, const std::string& main_name, Diagnostics& diagnostics,
                 OutputSink& out) {
    MESHPOST_TRY(validate(mesh));
    const AttributeChannel* nrm = first_channel(mesh, AttributeKind::Normal, 3);
    const AttributeChannel* col = ply_color(mesh);
    const AttributeChannel* tex = first_channel(mesh, AttributeKind::TexCoord, 2);
    std::vector<const AttributeChannel*> point_channels;
    for (const AttributeChannel* ch : {nrm, col})
        if (ch != nullptr) point_channels.push_back(ch);
    const bool identity =
        std::all_of(point_channels.begin(), point_channels.end(),
                    [](const AttributeChannel* ch) { return ch->binding == Binding::PerVertex; });
    DracoPoints pts;
    if (!identity) {
        std::vector<std::vector<std::uint32_t>> canon;
        for (const AttributeChannel* ch : point_channels)
            canon.push_back(written_value_numbers(*ch, ch == col));
        pts = draco_points(mesh, point_channels, canon);
    }
    const std::size_t nch = point_channels.size();
    const std::size_t npoints = identity ? mesh.positions.size() : pts.vertex.size();
    const std::span<const std::uint32_t> corners =
        identity ? std::span<const std::uint32_t>(mesh.indices) : pts.corner;
    const std::size_t faces = mesh.indices.size() / 3;
    auto vertex_of = [&](std::size_t p) {
        return identity ? static_cast<std::uint32_t>(p) : pts.vertex[p];
    };
    auto normal_of = [&](std::size_t p) { return identity ? vertex_of(p) : pts.value[p * nch]; };
    auto colour_of = [&](std::size_t p) {
        return identity ? vertex_of(p) : pts.value[p * nch + (nrm != nullptr ? 1 : 0)];
    };
    if (const std::size_t n =
            coincident_points(mesh, npoints, nrm, col, vertex_of, normal_of, colour_of);
        n > 0)
        diagnostics.push_back(Diagnostic{
            Diagnostic::Kind::Loss,
            "PLY output: " + std::to_string(n) + (n == 1 ? " vertex equals" : " vertices equal") +
                " another in position and every property written; reading the file merges "
                "them (PLY cannot keep coincident vertices apart)",
            {main_name}});
    out.append("ply\nformat binary_little_endian 1.0\nelement vertex ");
    out.number(npoints);
    out.append("\nproperty float x\nproperty float y\nproperty float z\n");
    if (nrm != nullptr) out.append("property float nx\nproperty float ny\nproperty float nz\n");
    if (col != nullptr) {
        out.append("property uchar red\nproperty uchar green\nproperty uchar blue\n");
        if (col->components == 4) out.append("property uchar alpha\n");
    }
    out.append("element face ");
    out.number(faces);
    out.append("\nproperty list uchar int vertex_indices\n");
    if (tex != nullptr) out.append("property list uchar float texcoord\n");
    out.append("end_header\n");
    static_assert(sizeof(Vec3f) == 12);
    for (std::size_t p = 0; p < npoints; ++p) {
        out.append(reinterpret_cast<const char*>(&mesh.positions[vertex_of(p)]), sizeof(Vec3f));
        if (nrm != nullptr) {
            const std::uint32_t n = normal_of(p);
            out.append(reinterpret_cast<const char*>(&nrm->values[3 * std::size_t{n}]),
                       3 * sizeof(float));
        }
        if (col != nullptr) {
            const std::uint32_t c = colour_of(p);
            char rgba[4];
            for (std::size_t j = 0; j < col->components; ++j)
                rgba[j] = static_cast<char>(to_u8(col->values[col->components * c + j]));
            out.append(rgba, col->components);
        }
    }
    for (std::size_t f = 0; f < faces; ++f) {
        char rec[13];
        rec[0] = 3;
        std::memcpy(rec + 1, &corners[3 * f], 12);
        out.append(rec, sizeof rec);
        if (tex != nullptr) {
            float uv[6];
            for (std::size_t k = 0; k < 3; ++k) {
                const std::uint32_t t = detail::value_index(mesh, *tex, 3 * f + k);
                uv[2 * k] = tex->values[2 * std::size_t{t}];
                uv[2 * k + 1] = tex->values[2 * std::size_t{t} + 1];
            }
            out.push_back(char(6));
            out.append(reinterpret_cast<const char*>(uv), sizeof uv);
        }
    }
    return Ok{};
}

// Binary STL, byte for byte what mesh_to_draco + draco::StlEncoder (1.5.5) wrote:
// the 80-byte header "generated using Draco", the face count, and per face the
// normal norm(cross(p1 - p0, p2 - p0)) in float arithmetic as Draco's VectorD
// computes it, the three corners and a zero attribute word.
Status write_stl(const Mesh& mesh, OutputSink& out) {
    MESHPOST_TRY(validate(mesh));
    constexpr std::string_view kName = "generated using Draco";  // padded to 80 bytes
    out.append(kName);
    out.append(80 - kName.size(), ' ');
    const auto faces = static_cast<std::uint32_t>(mesh.indices.size() / 3);
    out.append(reinterpret_cast<const char*>(&faces), 4);
    for (std::size_t f = 0; f < faces; ++f) {
        const Vec3f& a = mesh.positions[mesh.indices[3 * f]];
        const Vec3f& b = mesh.positions[mesh.indices[3 * f + 1]];
        const Vec3f& c = mesh.positions[mesh.indices[3 * f + 2]];
        const float u[3] = {b.x - a.x, b.y - a.y, b.z - a.z};
        const float w[3] = {c.x - a.x, c.y - a.y, c.z - a.z};
        float rec[12] = {(u[1] * w[2]) - (u[2] * w[1]), (u[2] * w[0]) - (u[0] * w[2]),
                         (u[0] * w[1]) - (u[1] * w[0])};
        float sq = 0;
        for (int k = 0; k < 3; ++k) sq += rec[k] * rec[k];
        const float magnitude = std::sqrt(sq);
        if (magnitude != 0)
            for (int k = 0; k < 3; ++k) rec[k] /= magnitude;
        std::memcpy(&rec[3], &a, 12);
        std::memcpy(&rec[6], &b, 12);
        std::memcpy(&rec[9], &c, 12);
        out.append(reinterpret_cast<const char*>(rec), sizeof rec);
        out.append(2, '\0');
    }
    return Ok{};
}

// What write_simple_mesh writes of a flattened mesh: the diagnostics for the
// channels the format drops, and the mesh without them.
Mesh trim_for(Mesh mesh, Format format, const std::string& main_name, Diagnostics& diagnostics) {
    const char* what = display_name(format);
    // Which channels each Draco encoder writes.
    for (const AttributeChannel& ch : mesh.attributes) {
        bool kept = false;
        if (format == Format::Obj)
            kept = (ch.kind == AttributeKind::Normal && ch.components == 3) ||
                   (ch.kind == AttributeKind::TexCoord && ch.components == 2);
        else if (format == Format::Ply)
            kept = &ch == first_channel(mesh, AttributeKind::Normal, 3) || &ch == ply_color(mesh) ||
                   &ch == first_channel(mesh, AttributeKind::TexCoord, 2);
        if (!kept)
            diagnostics.push_back(
                Diagnostic{Diagnostic::Kind::Loss,
                           std::string(what) + " output: attribute " + ch.name + " is not written",
                           {main_name}});
    }
    Mesh trimmed = std::move(mesh);
    std::vector<bool> keep(trimmed.attributes.size());
    for (std::size_t i = 0; i < keep.size(); ++i) {
        const AttributeChannel& ch = trimmed.attributes[i];
        if (format == Format::Obj)
            keep[i] = (ch.kind == AttributeKind::Normal && ch.components == 3) ||
                      (ch.kind == AttributeKind::TexCoord && ch.components == 2);
        else if (format == Format::Ply)
            keep[i] = &ch == first_channel(trimmed, AttributeKind::Normal, 3) ||
                      &ch == ply_color(trimmed) ||
                      &ch == first_channel(trimmed, AttributeKind::TexCoord, 2);
    }
    std::size_t i = 0;
    std::erase_if(trimmed.attributes, [&](const AttributeChannel&) { return !keep[i++]; });
    if (format == Format::Ply)
        if (const std::size_t n = colors_rounded_by_ply(trimmed); n > 0)
            diagnostics.push_back(
                Diagnostic{Diagnostic::Kind::Loss,
                           std::string(what) + " output: colours are written with 8 bits; " +
                               std::to_string(n) + (n == 1 ? " component is" : " components are") +
                               " rounded (glTF keeps them exactly)",
                           {main_name}});
    return trimmed;
}

}  // namespace

Status write_simple_mesh_to(const Scene& scene, Format format, const std::string& main_name,
                            Diagnostics& diagnostics, OutputSink& out) {
    // std::bad_alloc only: any other exception goes on to the caller (write_simple_mesh
    // names it).
    return guard_exceptions(
        {.out_of_memory = "out of memory while encoding"}, SourceLocation{main_name},
        [&]() -> Status {
            MESHPOST_ASSIGN_OR_RETURN(
                Mesh mesh, flatten_scene(scene, display_name(format), main_name, diagnostics));
            if (format == Format::Off) return write_off(mesh, diagnostics, out);
            const Mesh trimmed = trim_for(std::move(mesh), format, main_name, diagnostics);
            if (format == Format::Ply) return write_ply(trimmed, main_name, diagnostics, out);
            if (format == Format::Stl) return write_stl(trimmed, out);
            report_obj_rounding(trimmed, main_name, diagnostics);
            return write_obj(trimmed, main_name, out);
        });
}

Result<Scene> read_simple_mesh(std::span<const std::uint8_t> bytes, Format format,
                               const ReadContext& ctx) {
    return guard_exceptions(
        {.out_of_memory = "out of memory while decoding", .threw = "decoder threw: "}, ctx.at(),
        [&]() -> Result<Scene> {
            Result<Mesh> mesh = format == Format::Ply   ? read_ply(bytes, ctx)
                                : format == Format::Obj ? read_obj(bytes, ctx)
                                : format == Format::Off ? read_off(bytes, ctx)
                                                        : read_stl(bytes, ctx);
            if (!mesh) return std::move(mesh).error();
            const std::string stem = name_stem(ctx.name);
            Scene scene = Scene::from_mesh(std::move(mesh).value(), stem);
            scene.shapes[0].source_node = display_name(format);
            return scene;
        });
}

Result<std::vector<EncodedFile>> write_simple_mesh(const Scene& scene, Format format,
                                                   const WriteOptions& /*options*/,
                                                   const std::string& main_name,
                                                   Diagnostics& diagnostics) {
    return guard_exceptions(
        {.out_of_memory = "out of memory while encoding", .threw = "encoder threw: "},
        SourceLocation{main_name}, [&]() -> Result<std::vector<EncodedFile>> {
            // Straight from the mesh arrays (OBJ, PLY, STL: the same bytes as Draco's
            // encoders, OFF as OpenMesh's writer; tests/io/mesh_formats/*_writer_test.cpp).
            std::vector<EncodedFile> files(1);
            VectorSink sink(files[0].bytes, OutputSink::kDefaultBuffer);
            MESHPOST_TRY(write_simple_mesh_to(scene, format, main_name, diagnostics, sink));
            sink.flush();
            return files;
        });
}

}  // namespace meshpost::detail
