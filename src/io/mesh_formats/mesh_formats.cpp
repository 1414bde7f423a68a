// SPDX-License-Identifier: Apache-2.0
// OBJ, PLY, STL read through Draco's decoders (and the plain binary PLY
// directly); OBJ, PLY and STL written straight from the mesh arrays, byte for
// byte what Draco's encoders wrote; OFF through OpenMesh (off_openmesh.cpp).
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/io/obj_decoder.h>
#include <draco/io/ply_decoder.h>
#include <draco/io/ply_reader.h>
#include <draco/io/stl_decoder.h>
#include <draco/mesh/mesh.h>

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
#include "core/scene_graph.h"
#include "io/bytes/output_sink.h"
#include "io/draco/draco_convert.h"
#include "io/formats.h"
#include "io/mesh_formats/off_openmesh.h"
#include "io/mesh_formats/ply_plain.h"
#include "io/sandbox/decode_guard.h"

namespace meshpost::detail {
namespace {

const char* upper_name(Format f) {
    switch (f) {
        case Format::Obj:
            return "OBJ";
        case Format::Ply:
            return "PLY";
        case Format::Stl:
            return "STL";
        case Format::Off:
            return "OFF";
        default:
            return "mesh";
    }
}

Error draco_error(const char* what, const draco::Status& st, const ReadContext& ctx) {
    return make_error(ErrorCode::Parse,
                      std::string(what) + " decoder (Draco): " + st.error_msg_string(), ctx.at());
}

// Draco's PLY decoder merges identical vertices and skips properties it does not
// know; say so (PlyReader is Draco's own PLY parser).
void report_ply_gaps(std::span<const std::uint8_t> bytes, const draco::Mesh& dm,
                     const ReadContext& ctx) {
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::PlyReader reader;
    if (!reader.Read(&buffer).ok()) return;
    static const std::set<std::string> kVertexProps = {"x",  "y",   "z",     "nx",   "ny",
                                                       "nz", "red", "green", "blue", "alpha"};
    std::string unread;
    const draco::PlyElement* vertex = reader.GetElementByName("vertex");
    const draco::PlyElement* face = reader.GetElementByName("face");
    int other = 0;
    for (int e = 0; e < reader.num_elements(); ++e) {
        const draco::PlyElement& el = reader.element(e);
        if (&el != vertex && &el != face) {
            ++other;
            continue;
        }
        for (int p = 0; p < el.num_properties(); ++p) {
            const std::string& name = el.property(p).name();
            const bool known = &el == vertex ? kVertexProps.count(name) > 0
                                             : (name == "vertex_indices" || name == "vertex_index");
            if (!known)
                unread += (unread.empty() ? "" : ", ") +
                          std::string(&el == vertex ? "vertex." : "face.") + name;
        }
    }
    if (other > 0)
        unread += (unread.empty() ? "" : ", ") + std::to_string(other) + " other element(s)";
    if (!unread.empty()) ctx.report(Diagnostic::Kind::Loss, "PLY properties not read: " + unread);
    const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (vertex != nullptr && pos != nullptr &&
        pos->size() < static_cast<std::size_t>(vertex->num_entries()))
        ctx.report(
            Diagnostic::Kind::Repair,
            "Draco's PLY decoder merged " +
                std::to_string(static_cast<std::size_t>(vertex->num_entries()) - pos->size()) +
                " of " + std::to_string(vertex->num_entries()) +
                " vertices whose position equals another's");
}

// Draco's ObjDecoder (1.5.5) uses face indices unchecked (a position index past
// the vertices, or a relative one before the first, writes out of bounds: fuzz
// finding). This pass reads the file the way ObjDecoder does -- the same line
// prefixes ("v ", "vt", "vn", "f"), the same index syntax, relative indices
// against the counts so far -- and rejects any index Draco would misuse, naming
// line and column. Syntax errors are left to Draco, which reports them.
Status check_obj_indices(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    const char* const text = reinterpret_cast<const char*>(bytes.data());
    const std::size_t n = bytes.size();
    auto is_space = [](char c) {
        return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
    };
    struct FaceLine {
        std::size_t offset;
        std::uint32_t line;
        std::size_t line_start;
        std::uint64_t pos_so_far, tex_so_far, nrm_so_far;
    };
    std::vector<FaceLine> faces;
    std::uint64_t pos = 0, tex = 0, nrm = 0;
    std::uint32_t line = 1;
    std::size_t line_start = 0;
    std::size_t i = 0;
    auto skip_line = [&] {
        while (i < n && text[i] != '\n') ++i;
        if (i < n) {
            ++i;
            ++line;
            line_start = i;
        }
    };
    while (true) {
        while (i < n && is_space(text[i])) {
            if (text[i] == '\n') {
                ++line;
                line_start = i + 1;
            }
            ++i;
        }
        if (i >= n) break;
        const char c0 = text[i], c1 = i + 1 < n ? text[i + 1] : '\0';
        if (c0 == 'v' && c1 == ' ')
            ++pos;
        else if (c0 == 'v' && c1 == 'n')
            ++nrm;
        else if (c0 == 'v' && c1 == 't')
            ++tex;
        else if (c0 == 'f')
            faces.push_back(FaceLine{i + 1, line, line_start, pos, tex, nrm});
        skip_line();
    }
    for (const FaceLine& f : faces) {
        std::size_t k = f.offset;
        auto where = [&](std::size_t at) {
            return ctx.at(f.line, static_cast<std::uint32_t>(at - f.line_start + 1));
        };
        // ParseSignedInt: optional sign, digits accumulated in uint32 (wrapping).
        auto parse_int = [&](std::int64_t& out) {
            bool negative = false;
            if (k < n && (text[k] == '+' || text[k] == '-')) negative = text[k++] == '-';
            std::uint32_t v = 0;
            bool digit = false;
            while (k < n && text[k] >= '0' && text[k] <= '9') {
                v = v * 10u + static_cast<std::uint32_t>(text[k++] - '0');
                digit = true;
            }
            if (!digit) return false;
            out = static_cast<std::int32_t>(negative ? 0u - v : v);
            return out != 0;
        };
        auto check = [&](std::int64_t index, std::uint64_t total, std::uint64_t so_far,
                         const char* what, std::size_t at) -> Status {
            const std::string plural = what[0] == 'v' ? "vertices" : what + std::string("s");
            if (total == 0 && what[0] != 'v') return Ok{};  // Draco ignores the channel
            const bool ok = index > 0 ? static_cast<std::uint64_t>(index) <= total
                                      : static_cast<std::uint64_t>(-index) <= so_far;
            if (ok) return Ok{};
            return make_error(
                ErrorCode::Parse,
                "OBJ face " + std::string(what) + " index " + std::to_string(index) +
                    (index > 0 ? " is past the " + std::to_string(total)
                               : " reaches before the first of the " + std::to_string(so_far)) +
                    " " + plural + (index > 0 ? " in the file" : " defined so far"),
                where(at));
        };
        int parsed = 0;
        for (int corner = 0; corner < 8; ++corner, ++parsed) {
            while (k < n && (text[k] == ' ' || text[k] == '\t')) ++k;
            std::size_t at = k;
            std::int64_t v = 0, t = 0, nn = 0;
            if (!parse_int(v)) break;
            MESHPOST_TRY(check(v, pos, f.pos_so_far, "vertex", at));
            if (k >= n || text[k] != '/') continue;
            ++k;
            if (k >= n) break;
            if (text[k] != '/') {
                at = k;
                if (!parse_int(t)) break;
                MESHPOST_TRY(check(t, tex, f.tex_so_far, "texture coordinate", at));
            }
            if (k < n && text[k] == '/') {
                ++k;
                at = k;
                if (!parse_int(nn)) break;
                MESHPOST_TRY(check(nn, nrm, f.nrm_so_far, "normal", at));
            }
        }
        // Draco sizes the faces from the whitespace-separated tokens of the line
        // but maps only the corners that parse; the rest would stay unmapped.
        int tokens = 0;
        for (std::size_t q = f.offset; q < n && text[q] != '\n';) {
            if (is_space(text[q])) {
                ++q;
                continue;
            }
            ++tokens;
            while (q < n && !is_space(text[q])) ++q;
        }
        if (parsed >= 3 && tokens != parsed)
            return make_error(ErrorCode::Parse,
                              "OBJ face line has " + std::to_string(tokens) +
                                  " entries but only the first " + std::to_string(parsed) +
                                  " are vertex indices (v, v/vt, v//vn or v/vt/vn)",
                              where(f.offset));
    }
    return Ok{};
}

Result<Mesh> decode_with_draco(std::span<const std::uint8_t> bytes, Format format,
                               const ReadContext& ctx) {
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    const char* what = upper_name(format);
    std::unique_ptr<draco::Mesh> dm;
    if (format == Format::Obj) {
        MESHPOST_TRY(check_obj_indices(bytes, ctx));
        dm = std::make_unique<draco::Mesh>();
        draco::ObjDecoder dec;
        dec.set_deduplicate_input_values(false);  // keep the file's vertices (no silent weld)
        const draco::Status st = dec.DecodeFromBuffer(&buffer, dm.get());
        if (!st.ok()) return draco_error(what, st, ctx);
    } else if (format == Format::Ply) {
        dm = std::make_unique<draco::Mesh>();
        draco::PlyDecoder dec;
        const draco::Status st = dec.DecodeFromBuffer(&buffer, dm.get());
        if (!st.ok()) return draco_error(what, st, ctx);
        report_ply_gaps(bytes, *dm, ctx);
    } else {
        // Binary STL framing (80-byte header, uint32 count, 50 bytes per triangle),
        // checked first: Draco's StlDecoder reads past short buffers.
        if (bytes.size() < 84)
            return make_error(ErrorCode::Parse,
                              "truncated binary STL: " + std::to_string(bytes.size()) +
                                  " bytes, the header needs 84",
                              ctx.at_byte(bytes.size()));
        std::uint32_t count = 0;
        std::memcpy(&count, bytes.data() + 80, 4);
        const std::uint64_t need = 84 + 50ull * count;
        if (ctx.options != nullptr && count > ctx.options->limits.max_faces)
            return make_error(
                ErrorCode::LimitExceeded,
                "binary STL declares " + std::to_string(count) + " triangles, over the limit of " +
                    std::to_string(ctx.options->limits.max_faces) + " (raise it with --max-faces)",
                ctx.at_byte(80));
        if (need > bytes.size())
            return make_error(ErrorCode::Parse,
                              "truncated binary STL: " + std::to_string(count) +
                                  " triangles need " + std::to_string(need) +
                                  " bytes, the file has " + std::to_string(bytes.size()),
                              ctx.at_byte(bytes.size()));
        draco::StlDecoder dec;
        auto r = dec.DecodeFromBuffer(&buffer);
        if (!r.ok()) return draco_error(what, r.status(), ctx);
        dm = std::move(r).value();
    }
    FromDracoOptions opt;
    opt.what = what;
    // STL is a triangle soup: identical corner positions are one vertex.
    opt.weld_duplicate_positions = format == Format::Stl;
    opt.report_weld = false;
    const std::uint64_t faces = dm->num_faces();
    MESHPOST_ASSIGN_OR_RETURN(Mesh mesh, mesh_from_draco(*dm, ctx, opt));
    if (format == Format::Stl && 3 * faces > mesh.vertex_count())
        ctx.report(Diagnostic::Kind::Repair, "welded the STL triangle soup (" +
                                                 std::to_string(3 * faces) + " corners) into " +
                                                 std::to_string(mesh.vertex_count()) +
                                                 " vertices by identical position");
    return mesh;
}

// Draco's OBJ, PLY and STL decoders (1.5.5) read past their buffers on some
// malformed files (the ASan byte-flip test found a SEGV in PlyReader), so they run
// in the decoder child process too: a crash there is a parse error here.
Result<Mesh> decode_with_draco_isolated(std::span<const std::uint8_t> bytes, Format format,
                                        const ReadContext& ctx) {
    return run_guarded_mesh(
        [&](const ReadContext& c) { return decode_with_draco(bytes, format, c); }, ctx,
        std::string("Draco's ") + upper_name(format));
}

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
        diagnostics.push_back(
            Diagnostic{Diagnostic::Kind::Loss,
                       "OBJ output: 6 decimal places (as Draco's OBJ encoder wrote them); " +
                           std::to_string(changed) +
                           " position coordinates are rounded (PLY, STL, OFF and glTF keep "
                           "them exactly)",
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
// mesh whose channels are not all per vertex: per vertex, one point for each
// distinct tuple of channel value indices in first-corner order, the points of
// vertex 0 first; a vertex no face uses gets one point with index v (per-vertex
// channel) or 0. Draco's encoders write these points.
struct DracoPoints {
    std::vector<std::uint32_t> vertex;  // point -> vertex
    std::vector<std::uint32_t> value;   // point -> value index of `channel`
    std::vector<std::uint32_t> corner;  // corner -> point
};

DracoPoints draco_points(const Mesh& mesh, const AttributeChannel* channel) {
    std::vector<const AttributeChannel*> channels;
    for (const AttributeChannel& ch : mesh.attributes)
        if (ch.value_count() > 0) channels.push_back(&ch);
    const std::size_t nch = channels.size();
    std::size_t which = 0;
    for (std::size_t i = 0; i < nch; ++i)
        if (channels[i] == channel) which = i;
    const std::size_t nverts = mesh.positions.size();
    std::vector<std::uint32_t> point_vertex, point_idx, next;
    std::vector<std::uint32_t> head(nverts, kInvalidIndex), key(nch);
    DracoPoints pts;
    pts.corner.resize(mesh.indices.size());
    for (std::size_t c = 0; c < mesh.indices.size(); ++c) {
        const std::uint32_t v = mesh.indices[c];
        for (std::size_t i = 0; i < nch; ++i) key[i] = detail::value_index(mesh, *channels[i], c);
        std::uint32_t found = kInvalidIndex;
        for (std::uint32_t p = head[v]; p != kInvalidIndex; p = next[p])
            if (nch == 0 || std::equal(key.begin(), key.end(), point_idx.begin() + p * nch)) {
                found = p;
                break;
            }
        if (found == kInvalidIndex) {
            found = static_cast<std::uint32_t>(point_vertex.size());
            point_vertex.push_back(v);
            point_idx.insert(point_idx.end(), key.begin(), key.end());
            next.push_back(head[v]);
            head[v] = found;
        }
        pts.corner[c] = found;
    }
    std::vector<std::uint32_t> start(nverts + 1, 0);
    for (const std::uint32_t v : point_vertex) ++start[v + 1];
    for (std::size_t v = 0; v < nverts; ++v)
        if (head[v] == kInvalidIndex) ++start[v + 1];
    for (std::size_t v = 0; v < nverts; ++v) start[v + 1] += start[v];
    std::vector<std::uint32_t> new_id(point_vertex.size());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t p = 0; p < point_vertex.size(); ++p) new_id[p] = fill[point_vertex[p]]++;
    pts.vertex.resize(start[nverts]);
    if (channel != nullptr) pts.value.resize(start[nverts]);
    for (std::size_t p = 0; p < point_vertex.size(); ++p) {
        pts.vertex[new_id[p]] = point_vertex[p];
        if (channel != nullptr) pts.value[new_id[p]] = point_idx[p * nch + which];
    }
    for (std::uint32_t v = 0; v < nverts; ++v) {
        if (head[v] != kInvalidIndex) continue;
        const std::uint32_t p = fill[v]++;
        pts.vertex[p] = v;
        if (channel != nullptr) pts.value[p] = channel->binding == Binding::PerVertex ? v : 0;
    }
    for (std::uint32_t& cp : pts.corner) cp = new_id[cp];
    return pts;
}

// PLY, byte for byte what mesh_to_draco + draco::PlyEncoder (1.5.5) wrote:
// binary little-endian, float x y z (and nx ny nz for the first 3-component
// normal channel) per Draco point, then "3" and three int point indices per
// face. When every channel is per vertex (the usual case, and every refined
// mesh without seams) the points are the vertices and nothing is copied.
Status write_ply(const Mesh& mesh, OutputSink& out) {
    MESHPOST_TRY(validate(mesh));
    const AttributeChannel* nrm = first_channel(mesh, AttributeKind::Normal, 3);
    const bool identity =
        std::all_of(mesh.attributes.begin(), mesh.attributes.end(), [](const AttributeChannel& ch) {
            return ch.value_count() == 0 || ch.binding == Binding::PerVertex;
        });
    DracoPoints pts;
    if (!identity) pts = draco_points(mesh, nrm);
    const std::size_t npoints = identity ? mesh.positions.size() : pts.vertex.size();
    const std::span<const std::uint32_t> corners =
        identity ? std::span<const std::uint32_t>(mesh.indices) : pts.corner;
    const std::size_t faces = mesh.indices.size() / 3;
    out.append("ply\nformat binary_little_endian 1.0\nelement vertex ");
    out.number(npoints);
    out.append("\nproperty float x\nproperty float y\nproperty float z\n");
    if (nrm != nullptr) out.append("property float nx\nproperty float ny\nproperty float nz\n");
    out.append("element face ");
    out.number(faces);
    out.append("\nproperty list uchar int vertex_indices\nend_header\n");
    static_assert(sizeof(Vec3f) == 12);
    for (std::size_t p = 0; p < npoints; ++p) {
        const std::uint32_t v = identity ? static_cast<std::uint32_t>(p) : pts.vertex[p];
        out.append(reinterpret_cast<const char*>(&mesh.positions[v]), sizeof(Vec3f));
        if (nrm != nullptr) {
            const std::uint32_t n = identity ? v : pts.value[p];
            out.append(reinterpret_cast<const char*>(&nrm->values[3 * std::size_t{n}]),
                       3 * sizeof(float));
        }
    }
    for (std::size_t f = 0; f < faces; ++f) {
        char rec[13];
        rec[0] = 3;
        std::memcpy(rec + 1, &corners[3 * f], 12);
        out.append(rec, sizeof rec);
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
    const char* what = upper_name(format);
    // Which channels each Draco encoder writes.
    for (const AttributeChannel& ch : mesh.attributes) {
        bool kept = false;
        if (format == Format::Obj)
            kept = (ch.kind == AttributeKind::Normal && ch.components == 3) ||
                   (ch.kind == AttributeKind::TexCoord && ch.components == 2);
        else if (format == Format::Ply)
            kept = ch.kind == AttributeKind::Normal && ch.components == 3;
        if (!kept)
            diagnostics.push_back(
                Diagnostic{Diagnostic::Kind::Loss,
                           std::string(what) + " output: attribute " + ch.name + " is not written",
                           {main_name}});
    }
    Mesh trimmed = std::move(mesh);
    std::erase_if(trimmed.attributes, [&](const AttributeChannel& ch) {
        if (format == Format::Obj)
            return !((ch.kind == AttributeKind::Normal && ch.components == 3) ||
                     (ch.kind == AttributeKind::TexCoord && ch.components == 2));
        if (format == Format::Ply) return !(ch.kind == AttributeKind::Normal && ch.components == 3);
        return true;
    });
    return trimmed;
}

}  // namespace

// The common binary PLY -- little-endian, a vertex element of exactly float x, y,
// z and a face element of exactly one vertex_indices list -- read straight into a
// Mesh, without Draco's per-value attribute copies and deduplication. It gives the
// mesh Draco's path gives (tests/io/mesh_formats/ply_reader_test.cpp): for such a
// file, when no two vertices have bit-identical positions and every face has 3
// valid indices, Draco's deduplication changes nothing and its point order is the
// file's. Anything else -- other properties or elements, ASCII, big-endian,
// repeated positions, polygons, an index out of range, a size that does not add
// up, counts over the limits -- returns nullopt and goes to Draco's path as before
// (which reports or rejects it in its own words). Bounds-checked throughout, so
// it needs no decoder process.
std::optional<Mesh> read_plain_binary_ply(std::span<const std::uint8_t> bytes,
                                          const ReadContext& ctx) {
    if constexpr (std::endian::native != std::endian::little) return std::nullopt;
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    const std::size_t end = text.find("end_header\n");
    if (end == std::string_view::npos || end > 4096) return std::nullopt;
    const std::string_view header = text.substr(0, end);
    if (header.find('\r') != std::string_view::npos) return std::nullopt;
    std::vector<std::string_view> lines;
    for (std::size_t at = 0; at < header.size();) {
        const std::size_t nl = header.find('\n', at);
        if (nl == std::string_view::npos) return std::nullopt;
        const std::string_view line = header.substr(at, nl - at);
        if (!line.starts_with("comment")) lines.push_back(line);
        at = nl + 1;
    }
    auto count_of = [](std::string_view line,
                       std::string_view prefix) -> std::optional<std::uint64_t> {
        if (!line.starts_with(prefix)) return std::nullopt;
        std::uint64_t n = 0;
        const char* b = line.data() + prefix.size();
        const auto r = std::from_chars(b, line.data() + line.size(), n);
        if (r.ec != std::errc() || r.ptr != line.data() + line.size()) return std::nullopt;
        return n;
    };
    if (lines.size() != 8 || lines[0] != "ply" || lines[1] != "format binary_little_endian 1.0")
        return std::nullopt;
    const auto nv = count_of(lines[2], "element vertex ");
    if (!nv) return std::nullopt;
    for (int k = 0; k < 3; ++k) {
        const std::string_view axis = k == 0 ? "x" : k == 1 ? "y" : "z";
        const std::string_view l = lines[3 + k];
        if (l != std::string("property float ") + std::string(axis) &&
            l != std::string("property float32 ") + std::string(axis))
            return std::nullopt;
    }
    const auto nf = count_of(lines[6], "element face ");
    if (!nf) return std::nullopt;
    const std::string_view list = lines[7];
    std::size_t count_bytes = 0;
    for (const char* t : {"uchar", "uint8"})
        if (list.starts_with(std::string("property list ") + t + " ")) count_bytes = 1;
    for (const char* t : {"int", "int32", "uint", "uint32"})
        if (list.starts_with(std::string("property list ") + t + " ")) count_bytes = 4;
    if (count_bytes == 0) return std::nullopt;
    const std::string_view rest = list.substr(list.find(' ', 14) + 1);
    if (rest != "int vertex_indices" && rest != "int32 vertex_indices" &&
        rest != "uint vertex_indices" && rest != "uint32 vertex_indices" &&
        rest != "int vertex_index" && rest != "int32 vertex_index" && rest != "uint vertex_index" &&
        rest != "uint32 vertex_index")
        return std::nullopt;
    if (ctx.options != nullptr &&
        (*nv > ctx.options->limits.max_vertices || *nf > ctx.options->limits.max_faces))
        return std::nullopt;
    if (*nv == 0 || *nf == 0) return std::nullopt;
    const std::size_t data = end + 11;
    const std::uint64_t face_bytes = count_bytes + 12;
    if (*nv > (bytes.size() - data) / 12 || *nf > (bytes.size() - data - 12 * *nv) / face_bytes ||
        data + 12 * *nv + face_bytes * *nf != bytes.size())
        return std::nullopt;
    Mesh mesh;
    mesh.positions.resize(static_cast<std::size_t>(*nv));
    std::memcpy(mesh.positions.data(), bytes.data() + data, static_cast<std::size_t>(12 * *nv));
    mesh.indices.resize(static_cast<std::size_t>(3 * *nf));
    const std::uint8_t* f = bytes.data() + data + 12 * *nv;
    for (std::size_t i = 0; i < *nf; ++i, f += face_bytes) {
        std::uint32_t n = f[0];
        if (count_bytes == 4) std::memcpy(&n, f, 4);
        if (n != 3) return std::nullopt;
        std::memcpy(&mesh.indices[3 * i], f + count_bytes, 12);
    }
    for (const std::uint32_t v : mesh.indices)
        if (v >= *nv) return std::nullopt;
    // Bit-identical positions would be merged by Draco: leave those files to it.
    std::size_t cap = 16;
    while (cap < 2 * mesh.positions.size()) cap *= 2;
    std::vector<std::uint32_t> table(cap, 0xffffffffu);
    auto bits = [&](std::uint32_t v) {
        std::array<std::uint32_t, 3> w{};
        std::memcpy(w.data(), &mesh.positions[v], 12);
        return w;
    };
    for (std::uint32_t v = 0; v < mesh.positions.size(); ++v) {
        const std::array<std::uint32_t, 3> w = bits(v);
        std::uint64_t h = (w[0] * 0x9E3779B97F4A7C15ull) ^ (w[1] * 0xC2B2AE3D27D4EB4Full) ^
                          (w[2] * 0x165667B19E3779F9ull);
        h ^= h >> 29;
        for (std::size_t slot = h & (cap - 1);; slot = (slot + 1) & (cap - 1)) {
            if (table[slot] == 0xffffffffu) {
                table[slot] = v;
                break;
            }
            if (bits(table[slot]) == w) return std::nullopt;
        }
    }
    return mesh;
}

Status write_simple_mesh_to(const Scene& scene, Format format, const std::string& main_name,
                            Diagnostics& diagnostics, OutputSink& out) {
    try {
        MESHPOST_ASSIGN_OR_RETURN(Mesh mesh, flatten_scene(scene, upper_name(format), diagnostics));
        const Mesh trimmed = trim_for(std::move(mesh), format, main_name, diagnostics);
        if (format == Format::Ply) return write_ply(trimmed, out);
        if (format == Format::Stl) return write_stl(trimmed, out);
        report_obj_rounding(trimmed, main_name, diagnostics);
        return write_obj(trimmed, main_name, out);
    } catch (const std::bad_alloc&) {
        return make_error(ErrorCode::LimitExceeded, "out of memory while encoding",
                          SourceLocation{main_name});
    }
}

Result<Scene> read_simple_mesh(std::span<const std::uint8_t> bytes, Format format,
                               const ReadContext& ctx) {
    try {
        // Draco reads binary STL only; ASCII STL ("solid" and a "facet") goes to OpenMesh.
        const std::string_view head(reinterpret_cast<const char*>(bytes.data()),
                                    std::min<std::size_t>(bytes.size(), 512));
        const bool ascii_stl = format == Format::Stl && head.starts_with("solid") &&
                               head.find("facet") != std::string_view::npos;
        std::optional<Mesh> plain;
        if (format == Format::Ply) plain = read_plain_binary_ply(bytes, ctx);
        Result<Mesh> mesh = plain                   ? Result<Mesh>(std::move(*plain))
                            : format == Format::Off ? read_off_openmesh(bytes, ctx)
                            : ascii_stl             ? read_ascii_stl_openmesh(bytes, ctx)
                                        : decode_with_draco_isolated(bytes, format, ctx);
        if (!mesh) return std::move(mesh).error();
        std::string stem = std::filesystem::path(ctx.name).stem().string();
        Scene scene = Scene::from_mesh(std::move(mesh).value(), stem);
        scene.shapes[0].source_node = upper_name(format);
        return scene;
    } catch (const std::bad_alloc&) {
        return make_error(ErrorCode::LimitExceeded, "out of memory while decoding", ctx.at());
    } catch (const std::exception& e) {
        return make_error(ErrorCode::Internal, std::string("decoder threw: ") + e.what(), ctx.at());
    }
}

Result<std::vector<EncodedFile>> write_simple_mesh(const Scene& scene, Format format,
                                                   const WriteOptions& /*options*/,
                                                   const std::string& main_name,
                                                   Diagnostics& diagnostics) {
    try {
        if (format == Format::Off) {
            MESHPOST_ASSIGN_OR_RETURN(Mesh mesh, flatten_scene(scene, "OFF", diagnostics));
            MESHPOST_ASSIGN_OR_RETURN(auto bytes, write_off_openmesh(mesh, diagnostics));
            return std::vector<EncodedFile>{EncodedFile{"", std::move(bytes)}};
        }
        // OBJ, PLY, STL: straight from the mesh arrays (the same bytes as Draco's
        // encoders, tests/io/mesh_formats/*_writer_test.cpp).
        std::vector<EncodedFile> files(1);
        VectorSink sink(files[0].bytes, OutputSink::kDefaultBuffer);
        MESHPOST_TRY(write_simple_mesh_to(scene, format, main_name, diagnostics, sink));
        sink.flush();
        return files;
    } catch (const std::bad_alloc&) {
        return make_error(ErrorCode::LimitExceeded, "out of memory while encoding",
                          SourceLocation{main_name});
    } catch (const std::exception& e) {
        return make_error(ErrorCode::Internal, std::string("encoder threw: ") + e.what(),
                          SourceLocation{main_name});
    }
}

}  // namespace meshpost::detail
