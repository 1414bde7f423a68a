// SPDX-License-Identifier: Apache-2.0
// PLY reader, ASCII and binary (both byte orders), without Draco (ROBUSTNESS.md
// limits, N1; counts checked against the bytes before anything is reserved). It
// gives the Mesh that Draco's PlyDecoder (1.5.5) + mesh_from_draco gave: vertex
// x y z; NORMAL from nx ny nz; COLOR_0 from red green blue alpha (the ones present,
// uint8 read as value / 255); faces from the vertex_indices (or vertex_index) list,
// TEXCOORD_0 from the face's texcoord list (u v per corner, as MeshLab and Draco's
// encoder write it) or from the vertex's s t / u v / texture_u texture_v,
// fan-triangulated (v0, vi, vi+1), lists under 3 skipped; vertices whose positions
// are bit-identical merged into one, as Draco's deduplication did, with the other
// channels per corner where the merged vertices disagree (a seam, not reported; a
// vertex equal to another in every property read is a duplicate: reported). Everything
// else is reported as not read. Deliberate differences, on files the old path
// refused: any numeric type for x y z and nx ny nz (Draco: float32/int32, float32),
// an index past the vertices is an error naming its byte or line (Draco read it).
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/mesh_formats/readers.h"

namespace meshpost::detail {
namespace {

enum class PlyType : std::uint8_t { I8, U8, I16, U16, I32, U32, F32, F64 };

std::size_t size_of(PlyType t) {
    switch (t) {
        case PlyType::I8:
        case PlyType::U8:
            return 1;
        case PlyType::I16:
        case PlyType::U16:
            return 2;
        case PlyType::I32:
        case PlyType::U32:
        case PlyType::F32:
            return 4;
        case PlyType::F64:
            return 8;
    }
    return 1;
}

bool type_of(std::string_view s, PlyType& t) {
    struct Name {
        const char* name;
        PlyType type;
    };
    static constexpr Name kNames[] = {
        {"char", PlyType::I8},    {"int8", PlyType::I8},     {"uchar", PlyType::U8},
        {"uint8", PlyType::U8},   {"short", PlyType::I16},   {"int16", PlyType::I16},
        {"ushort", PlyType::U16}, {"uint16", PlyType::U16},  {"int", PlyType::I32},
        {"int32", PlyType::I32},  {"uint", PlyType::U32},    {"uint32", PlyType::U32},
        {"float", PlyType::F32},  {"float32", PlyType::F32}, {"double", PlyType::F64},
        {"float64", PlyType::F64}};
    for (const Name& n : kNames)
        if (s == n.name) {
            t = n.type;
            return true;
        }
    return false;
}

struct Prop {
    std::string name;
    PlyType type = PlyType::F32;
    bool is_list = false;
    PlyType count_type = PlyType::U8;
};

struct Element {
    std::string name;
    std::uint64_t count = 0;
    std::vector<Prop> props;
    std::uint32_t line = 0;
};

enum class Encoding : std::uint8_t { Ascii, Little, Big };

template <class T>
T load_as(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
}

// One binary scalar at p, byte-swapped first when `swap`.
double load_scalar(const char* p, PlyType t, bool swap) {
    unsigned char b[8];
    const std::size_t n = size_of(t);
    std::memcpy(b, p, n);
    if (swap)
        for (std::size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    switch (t) {
        case PlyType::I8:
            return static_cast<std::int8_t>(b[0]);
        case PlyType::U8:
            return b[0];
        case PlyType::I16:
            return load_as<std::int16_t>(b);
        case PlyType::U16:
            return load_as<std::uint16_t>(b);
        case PlyType::I32:
            return load_as<std::int32_t>(b);
        case PlyType::U32:
            return load_as<std::uint32_t>(b);
        case PlyType::F32:
            return load_as<float>(b);
        case PlyType::F64:
            return load_as<double>(b);
    }
    return 0;
}

// The body after end_header: scalar values one after another, as double.
class Body {
public:
    Body(const char* p, const char* end, const char* begin, Encoding enc, std::uint32_t line,
         const ReadContext& ctx)
        : p_(p), end_(end), begin_(begin), line_start_(p), line_(line), enc_(enc), ctx_(ctx) {}

    /// A place in the body, cheap to take; where() turns it into a location.
    struct Mark {
        const char* p;
        const char* line_start;
        std::uint32_t line;
    };
    Mark mark() {
        if (enc_ == Encoding::Ascii) skip_space();
        return Mark{p_, line_start_, line_};
    }
    SourceLocation where(const Mark& m) const {
        if (enc_ != Encoding::Ascii) return ctx_.at_byte(static_cast<std::uint64_t>(m.p - begin_));
        return ctx_.at(m.line, static_cast<std::uint32_t>(m.p - m.line_start + 1));
    }
    SourceLocation where() const { return where(Mark{p_, line_start_, line_}); }

    /// Binary only: the next n bytes without taking them, or nullptr.
    const char* peek(std::size_t n) const { return left() < n ? nullptr : p_; }
    /// Binary only: the next n bytes, or nullptr when fewer are left.
    const char* take(std::size_t n) {
        if (left() < n) return nullptr;
        const char* at = p_;
        p_ += n;
        return at;
    }
    bool swapped() const {
        return (enc_ == Encoding::Big) == (std::endian::native == std::endian::little);
    }
    std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }
    Encoding encoding() const { return enc_; }

    Status read(PlyType t, double& out) {
        if (enc_ == Encoding::Ascii) return read_ascii(t, out);
        const std::size_t n = size_of(t);
        if (left() < n)
            return make_error(ErrorCode::Parse, "PLY: the data ends early (truncated file)",
                              where());
        out = load_scalar(p_, t, swapped());
        p_ += n;
        return Ok{};
    }

    // Trailing bytes after the last element (binary) or tokens (ASCII).
    bool at_end() {
        if (enc_ == Encoding::Ascii) skip_space();
        return p_ == end_;
    }

private:
    void skip_space() {
        while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n')) {
            if (*p_ == '\n') {
                ++line_;
                line_start_ = p_ + 1;
            }
            ++p_;
        }
    }
    Status read_ascii(PlyType t, double& out) {
        skip_space();
        if (p_ == end_)
            return make_error(ErrorCode::Parse, "PLY: the data ends early (truncated file)",
                              where());
        const char* q = p_;
        if (*q == '+') ++q;
        if (t == PlyType::F32 || t == PlyType::F64) {
            std::from_chars_result r{};
            if (t == PlyType::F32) {
                float f = 0;
                r = std::from_chars(q, end_, f);
                out = f;
            } else {
                r = std::from_chars(q, end_, out);
            }
            if (r.ec == std::errc::result_out_of_range) {
                r = std::from_chars(q, end_, out);  // underflow: tiny as a double
                if (t == PlyType::F32) out = static_cast<float>(out);
            }
            if (r.ec != std::errc() || !separator(r.ptr))
                return make_error(ErrorCode::Parse, "PLY: a number expected", where());
            if (!std::isfinite(out))
                return make_error(ErrorCode::Parse, "PLY: not a finite number", where());
            p_ = r.ptr;
            return Ok{};
        }
        std::int64_t v = 0;
        const auto r = std::from_chars(q, end_, v);
        if (r.ec != std::errc() || !separator(r.ptr))
            return make_error(ErrorCode::Parse, "PLY: an integer expected", where());
        const std::int64_t lo = t == PlyType::I8    ? -128
                                : t == PlyType::I16 ? -32768
                                : t == PlyType::I32 ? -2147483648ll
                                                    : 0;
        const std::int64_t hi = t == PlyType::I8    ? 127
                                : t == PlyType::U8  ? 255
                                : t == PlyType::I16 ? 32767
                                : t == PlyType::U16 ? 65535
                                : t == PlyType::I32 ? 2147483647ll
                                                    : 4294967295ll;
        if (v < lo || v > hi)
            return make_error(ErrorCode::Parse, "PLY: integer out of its type's range", where());
        out = static_cast<double>(v);
        p_ = r.ptr;
        return Ok{};
    }
    bool separator(const char* r) const {
        return r == end_ || *r == ' ' || *r == '\t' || *r == '\r' || *r == '\n';
    }

    const char* p_;
    const char* end_;
    const char* begin_;
    const char* line_start_;
    std::uint32_t line_;
    Encoding enc_;
    const ReadContext& ctx_;
};

Error header_error(const ReadContext& ctx, std::uint32_t line, const std::string& msg,
                   ErrorCode code = ErrorCode::Parse) {
    return make_error(code, "PLY header: " + msg, ctx.at(line, 1));
}

std::vector<std::string_view> words(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        const std::size_t b = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > b) out.push_back(line.substr(b, i - b));
    }
    return out;
}

}  // namespace

// The face lists' texture coordinates, one u v per corner of `mesh` (whose indices
// are final): one value per distinct (vertex, u v), per vertex where every corner of
// a vertex agrees (channel_like_draco, each corner its own point).
// How many of the points are equal, bit for bit, to an earlier one in position and in
// each per-point property present (normals: 3, colours: ncol, uvs: 2 floats a point,
// empty when absent).
std::size_t duplicate_points(const std::vector<Vec3f>& positions, const std::vector<float>& normals,
                             const std::vector<float>& colors, int ncol,
                             const std::vector<float>& uvs) {
    const std::size_t n = positions.size();
    const std::size_t nn = normals.empty() ? 0 : 3;
    const auto nc = static_cast<std::size_t>(ncol);
    const std::size_t nu = uvs.empty() ? 0 : 2;
    const std::size_t row = 3 + nn + nc + nu;
    std::vector<float> rows(n * row);
    for (std::size_t p = 0; p < n; ++p) {
        float* r = rows.data() + p * row;
        std::memcpy(r, &positions[p], sizeof(Vec3f));
        if (nn > 0) std::memcpy(r + 3, normals.data() + p * nn, nn * sizeof(float));
        if (nc > 0) std::memcpy(r + 3 + nn, colors.data() + p * nc, nc * sizeof(float));
        if (nu > 0) std::memcpy(r + 3 + nn + nc, uvs.data() + p * nu, nu * sizeof(float));
    }
    std::vector<std::uint32_t> canon;
    return n - number_equal_floats(rows.data(), n, static_cast<int>(row), canon);
}

AttributeChannel corner_uvs(std::vector<float> uvs, const Mesh& mesh) {
    std::vector<std::uint32_t> iota(mesh.indices.size());
    std::iota(iota.begin(), iota.end(), 0u);
    return channel_like_draco("TEXCOORD_0", AttributeKind::TexCoord, 2, std::move(uvs),
                              mesh.indices, iota, iota, mesh.positions.size());
}

Result<Mesh> read_ply(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    const char* const begin = reinterpret_cast<const char*>(bytes.data());
    const char* const end = begin + bytes.size();
    const Limits lim = ctx.options != nullptr ? ctx.options->limits : Limits{};
    // Header: lines up to end_header (at most 64 KiB of them).
    std::vector<Element> elements;
    Encoding enc = Encoding::Ascii;
    bool has_format = false;
    const char* p = begin;
    std::uint32_t line = 0;
    bool ended = false;
    while (p < end && !ended) {
        const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p));
        if (nl == nullptr || static_cast<const char*>(nl) - begin > 65536)
            return header_error(ctx, line + 1, "no end_header line in the first 64 KiB");
        std::string_view l(p, static_cast<std::size_t>(static_cast<const char*>(nl) - p));
        p = static_cast<const char*>(nl) + 1;
        ++line;
        if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
        const std::vector<std::string_view> w = words(l);
        if (line == 1) {
            if (w.size() != 1 || w[0] != "ply")
                return header_error(ctx, 1, "the file does not start with 'ply'");
            continue;
        }
        if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
        if (w[0] == "format") {
            if (w.size() < 2) return header_error(ctx, line, "format without a value");
            if (w[1] == "ascii")
                enc = Encoding::Ascii;
            else if (w[1] == "binary_little_endian")
                enc = Encoding::Little;
            else if (w[1] == "binary_big_endian")
                enc = Encoding::Big;
            else
                return header_error(ctx, line, "unknown format '" + std::string(w[1]) + "'");
            has_format = true;
        } else if (w[0] == "element") {
            std::uint64_t n = 0;
            if (w.size() != 3 || std::from_chars(w[2].data(), w[2].data() + w[2].size(), n).ptr !=
                                     w[2].data() + w[2].size())
                return header_error(ctx, line, "element needs a name and a count");
            elements.push_back(Element{std::string(w[1]), n, {}, line});
        } else if (w[0] == "property") {
            if (elements.empty()) return header_error(ctx, line, "property before any element");
            Prop prop;
            if (w.size() == 5 && w[1] == "list") {
                prop.is_list = true;
                if (!type_of(w[2], prop.count_type) || !type_of(w[3], prop.type) ||
                    prop.count_type == PlyType::F32 || prop.count_type == PlyType::F64)
                    return header_error(ctx, line, "unknown list property types");
                prop.name = std::string(w[4]);
            } else if (w.size() == 3 && type_of(w[1], prop.type)) {
                prop.name = std::string(w[2]);
            } else {
                return header_error(ctx, line, "property needs a known type and a name");
            }
            elements.back().props.push_back(std::move(prop));
        } else if (w[0] == "end_header") {
            ended = true;
        } else {
            return header_error(ctx, line,
                                "unknown keyword '" + std::string(w[0].substr(0, 40)) + "'");
        }
    }
    if (!ended) return header_error(ctx, line, "no end_header line");
    if (!has_format) return header_error(ctx, line, "no format line");

    const Element* vertex = nullptr;
    const Element* face = nullptr;
    for (const Element& e : elements) {
        if (e.name == "vertex" && vertex == nullptr) vertex = &e;
        if (e.name == "face" && face == nullptr) face = &e;
    }
    if (vertex == nullptr) return header_error(ctx, line, "no vertex element");
    auto find = [](const Element* e, std::string_view name) -> int {
        if (e == nullptr) return -1;
        for (std::size_t i = 0; i < e->props.size(); ++i)
            if (!e->props[i].is_list && e->props[i].name == name) return static_cast<int>(i);
        return -1;
    };
    const int ix = find(vertex, "x"), iy = find(vertex, "y"), iz = find(vertex, "z");
    if (ix < 0 || iy < 0 || iz < 0)
        return header_error(ctx, vertex->line, "the vertex element has no x, y or z property");
    const int inx = find(vertex, "nx"), iny = find(vertex, "ny"), inz = find(vertex, "nz");
    const bool has_normals = inx >= 0 && iny >= 0 && inz >= 0;
    int icol[4] = {find(vertex, "red"), find(vertex, "green"), find(vertex, "blue"),
                   find(vertex, "alpha")};
    int ncol = 0;
    for (const int c : icol) ncol += c >= 0 ? 1 : 0;
    // Per-vertex texture coordinates, under the names PLY writers use.
    int ius = -1, ivt = -1;
    for (const auto& [u, v] : {std::pair{"s", "t"}, {"u", "v"}, {"texture_u", "texture_v"}})
        if (ius < 0 && find(vertex, u) >= 0 && find(vertex, v) >= 0)
            ius = find(vertex, u), ivt = find(vertex, v);
    int face_list = -1, uv_list = -1;
    if (face != nullptr)
        for (std::size_t i = 0; i < face->props.size(); ++i) {
            if (face_list < 0 && face->props[i].is_list &&
                (face->props[i].name == "vertex_indices" || face->props[i].name == "vertex_index"))
                face_list = static_cast<int>(i);
            if (uv_list < 0 && face->props[i].is_list && face->props[i].name == "texcoord")
                uv_list = static_cast<int>(i);
        }
    if (ius >= 0 && uv_list >= 0) ius = ivt = -1;  // the per-corner ones win
    // What is not read, in Draco's words.
    {
        std::string unread;
        int other = 0;
        for (const Element& e : elements) {
            if (&e != vertex && &e != face) {
                ++other;
                continue;
            }
            for (std::size_t i = 0; i < e.props.size(); ++i) {
                const std::string& n = e.props[i].name;
                const int k = static_cast<int>(i);
                const bool known = &e == vertex
                                       ? (n == "x" || n == "y" || n == "z" || n == "nx" ||
                                          n == "ny" || n == "nz" || n == "red" || n == "green" ||
                                          n == "blue" || n == "alpha" || k == ius || k == ivt)
                                       : (k == face_list || k == uv_list);
                if (!known)
                    unread += (unread.empty() ? "" : ", ") +
                              std::string(&e == vertex ? "vertex." : "face.") + n;
            }
        }
        if (other > 0)
            unread += (unread.empty() ? "" : ", ") + std::to_string(other) +
                      (other == 1 ? " other element" : " other elements");
        if (!unread.empty())
            ctx.report(Diagnostic::Kind::Loss, "PLY properties not read: " + unread);
    }
    const std::uint64_t nv = vertex->count;
    if (nv > lim.max_vertices)
        return header_error(ctx, vertex->line,
                            "declares " + std::to_string(nv) + " vertices, over the limit of " +
                                std::to_string(lim.max_vertices) +
                                " (raise it with --max-vertices)",
                            ErrorCode::LimitExceeded);
    if (face != nullptr && face->count > lim.max_faces)
        return header_error(ctx, face->line,
                            "declares " + std::to_string(face->count) +
                                " faces, over the limit of " + std::to_string(lim.max_faces) +
                                " (raise it with --max-faces)",
                            ErrorCode::LimitExceeded);

    Body body(p, end, begin, enc, line + 1, ctx);
    // Every entry takes at least one byte (binary) or two (a value and a space):
    // counts the bytes cannot hold are refused before anything is reserved.
    auto fits = [&](const Element& e) {
        std::uint64_t min = 0;
        for (const Prop& pr : e.props)
            min += pr.is_list ? size_of(pr.count_type) : size_of(pr.type);
        if (enc == Encoding::Ascii) min = 2 * e.props.size();
        return min == 0 || e.count <= body.left() / min;
    };
    std::vector<Vec3f> positions;
    std::vector<float> normals, colors, uvs;  // uvs: per vertex, or per triangle corner
    std::vector<float> face_uv;               // the current face's texcoord list
    std::size_t bad_uv_faces = 0;
    std::vector<std::uint32_t> file_index;  // corner -> file vertex
    std::size_t short_faces = 0;
    std::vector<double> row;
    auto store_vertex = [&](std::uint64_t i) -> Status {
        const auto v = static_cast<std::size_t>(i);
        positions[v] = {static_cast<float>(row[static_cast<std::size_t>(ix)]),
                        static_cast<float>(row[static_cast<std::size_t>(iy)]),
                        static_cast<float>(row[static_cast<std::size_t>(iz)])};
        if (!std::isfinite(positions[v].x) || !std::isfinite(positions[v].y) ||
            !std::isfinite(positions[v].z))
            return make_error(ErrorCode::Parse,
                              "PLY: vertex " + std::to_string(v) + " is not finite", body.where());
        if (ius >= 0) {
            uvs[2 * v] = static_cast<float>(row[static_cast<std::size_t>(ius)]);
            uvs[2 * v + 1] = static_cast<float>(row[static_cast<std::size_t>(ivt)]);
        }
        if (has_normals)
            for (int c = 0; c < 3; ++c)
                normals[3 * v + static_cast<std::size_t>(c)] =
                    static_cast<float>(row[static_cast<std::size_t>(c == 0   ? inx
                                                                    : c == 1 ? iny
                                                                             : inz)]);
        int slot = 0;
        for (const int c : icol) {
            if (c < 0) continue;
            const Prop& pr = vertex->props[static_cast<std::size_t>(c)];
            const double x = row[static_cast<std::size_t>(c)];
            const double scale = pr.type == PlyType::U8    ? 255.0
                                 : pr.type == PlyType::U16 ? 65535.0
                                                           : 1.0;
            colors[ncol * v + static_cast<std::size_t>(slot++)] =
                pr.type == PlyType::U8 ? static_cast<float>(x) / 255.0f
                                       : static_cast<float>(x / scale);
        }
        return Ok{};
    };
    for (const Element& e : elements) {
        if (!fits(e))
            return make_error(ErrorCode::Parse,
                              "PLY: element " + e.name + " declares " + std::to_string(e.count) +
                                  " entries, more than the rest of the file can hold",
                              body.where());
        if (e.props.empty()) continue;  // entries of no bytes: nothing to read
        const bool is_vertex = &e == vertex, is_face = &e == face;
        if (is_vertex) {
            positions.resize(static_cast<std::size_t>(nv));
            if (has_normals) normals.resize(static_cast<std::size_t>(3 * nv));
            if (ncol > 0) colors.resize(static_cast<std::size_t>(ncol * nv));
            if (ius >= 0) uvs.resize(static_cast<std::size_t>(2 * nv));
        }
        row.resize(e.props.size());
        std::uint64_t i = 0;
        // Binary fast paths for the common layouts (the loop below gives the same).
        const bool binary = body.encoding() != Encoding::Ascii;
        if (binary && is_face && e.props.size() == 1 && face_list == 0 &&
            e.props[0].count_type == PlyType::U8 &&
            (e.props[0].type == PlyType::I32 || e.props[0].type == PlyType::U32)) {
            const bool swap = body.swapped();
            file_index.reserve(3 * static_cast<std::size_t>(e.count));
            for (; i < e.count; ++i) {
                const char* q = body.peek(13);
                if (q == nullptr || q[0] != 3) break;  // the loop below: polygons, errors
                for (int k = 0; k < 3; ++k) {
                    std::uint32_t v = 0;
                    std::memcpy(&v, q + 1 + 4 * k, 4);
                    if (swap) v = __builtin_bswap32(v);
                    if (v >= nv) break;  // the loop below reports it
                    file_index.push_back(v);
                    if (k == 2) body.take(13);
                }
                if (body.peek(0) != q + 13) {
                    file_index.resize(3 * (file_index.size() / 3));
                    break;
                }
            }
        }
        if (binary && is_vertex) {
            std::size_t row_bytes = 0;
            std::vector<std::size_t> offset;
            bool fixed = true;
            for (const Prop& pr : e.props) {
                offset.push_back(row_bytes);
                row_bytes += size_of(pr.type);
                fixed = fixed && !pr.is_list;
            }
            const bool swap = body.swapped();
            // float x y z (and nx ny nz) first in a little-endian row: straight copies.
            const bool plain = fixed && !swap && e.props.size() >= 3 && ix == 0 && iy == 1 &&
                               iz == 2 && e.props[0].type == PlyType::F32 &&
                               e.props[1].type == PlyType::F32 && e.props[2].type == PlyType::F32;
            const bool plain_normals = plain && has_normals && inx == 3 && iny == 4 && inz == 5 &&
                                       e.props[3].type == PlyType::F32 &&
                                       e.props[4].type == PlyType::F32 &&
                                       e.props[5].type == PlyType::F32;
            if (plain && ncol == 0 && ius < 0 && (plain_normals || !has_normals) &&
                e.count <= body.left() / row_bytes) {
                const char* q = body.take(row_bytes * static_cast<std::size_t>(e.count));
                for (; i < e.count; ++i, q += row_bytes) {
                    Vec3f& pv = positions[static_cast<std::size_t>(i)];
                    std::memcpy(&pv, q, 12);
                    if (!std::isfinite(pv.x) || !std::isfinite(pv.y) || !std::isfinite(pv.z))
                        return make_error(ErrorCode::Parse,
                                          "PLY: vertex " + std::to_string(i) + " is not finite",
                                          ctx.at_byte(static_cast<std::uint64_t>(q - begin)));
                    if (plain_normals)
                        std::memcpy(&normals[3 * static_cast<std::size_t>(i)], q + 12, 12);
                }
            }
            for (; fixed && i < e.count; ++i) {
                const char* q = body.take(row_bytes);
                if (q == nullptr) break;  // the loop below reports the truncation
                for (std::size_t k = 0; k < e.props.size(); ++k)
                    row[k] = load_scalar(q + offset[k], e.props[k].type, swap);
                MESHPOST_TRY(store_vertex(i));
            }
        }
        for (; i < e.count; ++i) {
            const std::size_t corners_before = file_index.size();
            face_uv.clear();
            for (std::size_t k = 0; k < e.props.size(); ++k) {
                const Prop& pr = e.props[k];
                if (!pr.is_list) {
                    MESHPOST_TRY(body.read(pr.type, row[k]));
                    continue;
                }
                double count = 0;
                const Body::Mark list_at = body.mark();
                MESHPOST_TRY(body.read(pr.count_type, count));
                if (count < 0)
                    return make_error(ErrorCode::Parse, "PLY: a negative list length",
                                      body.where(list_at));
                const auto n = static_cast<std::uint64_t>(count);
                const bool indices = is_face && static_cast<int>(k) == face_list;
                if (indices && n > lim.max_polygon_size)
                    return make_error(ErrorCode::LimitExceeded,
                                      "PLY: face " + std::to_string(i) + " has " +
                                          std::to_string(n) + " vertices, over the limit of " +
                                          std::to_string(lim.max_polygon_size),
                                      body.where(list_at));
                if (n > body.left())
                    return make_error(ErrorCode::Parse, "PLY: the data ends early (truncated file)",
                                      body.where(list_at));
                const bool uv = is_face && static_cast<int>(k) == uv_list;
                const std::size_t first = file_index.size();
                for (std::uint64_t j = 0; j < n; ++j) {
                    const Body::Mark at = body.mark();
                    double v = 0;
                    MESHPOST_TRY(body.read(pr.type, v));
                    if (uv && j < 2 * lim.max_polygon_size)
                        face_uv.push_back(static_cast<float>(v));
                    if (!indices) continue;
                    if (!(v >= 0 && v < static_cast<double>(nv)))
                        return make_error(ErrorCode::Parse,
                                          "PLY: face " + std::to_string(i) + " index " +
                                              std::to_string(static_cast<std::int64_t>(v)) +
                                              " is past the " + std::to_string(nv) + " vertices",
                                          body.where(at));
                    const auto vi = static_cast<std::uint32_t>(v);
                    if (j < 3) {
                        file_index.push_back(vi);
                    } else {  // fan: v0, v(j-1), vj
                        if (file_index.size() / 3 >= lim.max_faces)
                            return make_error(ErrorCode::LimitExceeded,
                                              "PLY: more than " + std::to_string(lim.max_faces) +
                                                  " triangles (raise it with --max-faces)",
                                              body.where(at));
                        const std::uint32_t v0 = file_index[first];
                        const std::uint32_t prev = file_index.back();
                        file_index.insert(file_index.end(), {v0, prev, vi});
                    }
                }
                if (indices && n < 3) {
                    file_index.resize(first);
                    ++short_faces;
                }
            }
            if (is_vertex) MESHPOST_TRY(store_vertex(i));
            if (is_face && uv_list >= 0) {
                // The fan's corners: (0, t + 1, t + 2) of the face's own corners.
                const std::size_t made = (file_index.size() - corners_before) / 3;
                if (made > 0 && face_uv.size() != 2 * (made + 2)) {
                    ++bad_uv_faces;
                    face_uv.assign(2 * (made + 2), 0.0f);
                }
                for (std::size_t t = 0; t < made; ++t)
                    for (const std::size_t c : {std::size_t{0}, t + 1, t + 2})
                        uvs.insert(uvs.end(), {face_uv[2 * c], face_uv[2 * c + 1]});
            }
        }
    }
    if (bad_uv_faces > 0) {
        ctx.report(
            Diagnostic::Kind::Loss,
            "PLY: " + std::to_string(bad_uv_faces) +
                (bad_uv_faces == 1 ? " face's texcoord list does" : " faces' texcoord lists do") +
                " not give u v for each corner; texture coordinates not read");
        uvs.clear();
        uv_list = -1;
    }
    if (!body.at_end())
        ctx.report(Diagnostic::Kind::Loss, "PLY: bytes after the last element are ignored",
                   body.where());
    if (short_faces > 0)
        ctx.report(Diagnostic::Kind::Repair, "PLY: " + std::to_string(short_faces) +
                                                 " faces with fewer than 3 vertices skipped");

    // Bit-identical positions are one vertex (Draco's deduplication).
    Mesh mesh;
    std::vector<std::uint32_t> canon;
    const std::uint32_t distinct = number_equal_floats(
        reinterpret_cast<const float*>(positions.data()), positions.size(), 3, canon);
    const bool merged = distinct < positions.size();
    if (!merged) {
        mesh.positions = std::move(positions);
        mesh.indices = std::move(file_index);
        if (has_normals)
            mesh.attributes.push_back(AttributeChannel{
                "NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, std::move(normals), {}});
        if (ncol > 0)
            mesh.attributes.push_back(AttributeChannel{"COLOR_0",
                                                       AttributeKind::Color,
                                                       Binding::PerVertex,
                                                       static_cast<std::uint8_t>(ncol),
                                                       std::move(colors),
                                                       {}});
        if (ius >= 0)
            mesh.attributes.push_back(AttributeChannel{
                "TEXCOORD_0", AttributeKind::TexCoord, Binding::PerVertex, 2, std::move(uvs), {}});
        else if (uv_list >= 0)
            mesh.attributes.push_back(corner_uvs(std::move(uvs), mesh));
        return mesh;
    }
    // A point whose position another has but whose normal, colour or texture
    // coordinates differ is one corner of a seam: the only way PLY (and our writer,
    // and Draco's PlyEncoder) can give a vertex more than one normal, colour or uv.
    // Merged without a report, as the glTF reader merges split points. A point equal
    // to another in every property read is a duplicate vertex, not a seam: merging
    // it changes the connectivity the file gave, a repair.
    if (const std::size_t dups = duplicate_points(positions, normals, colors, ncol,
                                                  ius >= 0 ? uvs : std::vector<float>{});
        dups > 0)
        ctx.report(Diagnostic::Kind::Repair,
                   "merged " + std::to_string(dups) + " of " + std::to_string(positions.size()) +
                       " PLY vertices equal to another in position and every property read "
                       "(duplicates, not seams; as Draco's PLY decoder did)");
    mesh.positions.resize(distinct);
    for (std::size_t v = 0; v < positions.size(); ++v) mesh.positions[canon[v]] = positions[v];
    mesh.indices.resize(file_index.size());
    for (std::size_t c = 0; c < file_index.size(); ++c) mesh.indices[c] = canon[file_index[c]];
    std::vector<std::uint32_t> iota(positions.size());
    std::iota(iota.begin(), iota.end(), 0u);
    if (has_normals)
        mesh.attributes.push_back(channel_like_draco("NORMAL", AttributeKind::Normal, 3,
                                                     std::move(normals), canon, iota, file_index,
                                                     distinct));
    if (ncol > 0)
        mesh.attributes.push_back(channel_like_draco("COLOR_0", AttributeKind::Color, ncol,
                                                     std::move(colors), canon, iota, file_index,
                                                     distinct));
    if (ius >= 0)
        mesh.attributes.push_back(channel_like_draco("TEXCOORD_0", AttributeKind::TexCoord, 2,
                                                     std::move(uvs), canon, iota, file_index,
                                                     distinct));
    else if (uv_list >= 0)
        mesh.attributes.push_back(corner_uvs(std::move(uvs), mesh));
    return mesh;
}

}  // namespace meshpost::detail
