// SPDX-License-Identifier: Apache-2.0
// STL reader, binary and ASCII, without Draco or OpenMesh (ROBUSTNESS.md limits,
// N1). STL is a triangle soup: bit-identical corner positions become one vertex
// (first-occurrence order), reported. Binary: the Mesh Draco's StlDecoder (1.5.5) +
// mesh_from_draco gave -- the header's count checked against the bytes first, the
// facet normals a NORMAL channel (per vertex where the faces around a vertex agree,
// else per corner). ASCII: the Mesh OpenMesh's reader gave -- positions only, and
// triangles with a repeated vertex dropped (reported); unlike OpenMesh, faces that
// would be non-manifold keep their vertices (the refiner sees and reports them).
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "io/mesh_formats/readers.h"

namespace meshpost::detail {
namespace {

Error limit_error(std::uint64_t faces, std::uint64_t limit, SourceLocation where) {
    return make_error(ErrorCode::LimitExceeded,
                      "STL has " + std::to_string(faces) + " triangles, over the limit of " +
                          std::to_string(limit) + " (raise it with --max-faces)",
                      std::move(where));
}

// Welds the corner positions; returns the corner -> vertex map.
void weld(std::vector<Vec3f>& corners, Mesh& mesh, const ReadContext& ctx) {
    std::vector<std::uint32_t> canon;
    const std::uint32_t distinct = number_equal_floats(
        reinterpret_cast<const float*>(corners.data()), corners.size(), 3, canon);
    mesh.positions.resize(distinct);
    for (std::size_t c = 0; c < corners.size(); ++c) mesh.positions[canon[c]] = corners[c];
    mesh.indices = std::move(canon);
    if (corners.size() > distinct)
        ctx.report(Diagnostic::Kind::Repair, "welded the STL triangle soup (" +
                                                 std::to_string(corners.size()) +
                                                 " corners) into " + std::to_string(distinct) +
                                                 " vertices by identical position");
}

Result<Mesh> read_binary_stl(std::span<const std::uint8_t> bytes, const ReadContext& ctx,
                             const Limits& lim) {
    if (bytes.size() < 84)
        return make_error(
            ErrorCode::Parse,
            "truncated binary STL: " + std::to_string(bytes.size()) + " bytes, the header needs 84",
            ctx.at_byte(bytes.size()));
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (count > lim.max_faces) return limit_error(count, lim.max_faces, ctx.at_byte(80));
    const std::uint64_t need = 84 + 50ull * count;
    if (need > bytes.size())
        return make_error(ErrorCode::Parse,
                          "truncated binary STL: " + std::to_string(count) + " triangles need " +
                              std::to_string(need) + " bytes, the file has " +
                              std::to_string(bytes.size()),
                          ctx.at_byte(bytes.size()));
    if (3ull * count > 4ull * lim.max_vertices)
        return make_error(ErrorCode::LimitExceeded,
                          "STL has " + std::to_string(3ull * count) +
                              " corners, over 4 times the vertex limit of " +
                              std::to_string(lim.max_vertices) + " (raise it with --max-vertices)",
                          ctx.at_byte(80));
    std::vector<Vec3f> corners(3 * std::size_t{count});
    std::vector<float> normals(3 * std::size_t{count});
    const std::uint8_t* rec = bytes.data() + 84;
    for (std::size_t f = 0; f < count; ++f, rec += 50) {
        std::memcpy(&normals[3 * f], rec, 12);
        std::memcpy(&corners[3 * f], rec + 12, 36);
        for (int k = 0; k < 3; ++k) {
            const Vec3f& p = corners[3 * f + static_cast<std::size_t>(k)];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                return make_error(ErrorCode::Parse,
                                  "STL triangle " + std::to_string(f) + " corner " +
                                      std::to_string(k) + " is not finite",
                                  ctx.at_byte(static_cast<std::uint64_t>(rec - bytes.data()) + 12 +
                                              12 * static_cast<std::uint64_t>(k)));
        }
    }
    Mesh mesh;
    weld(corners, mesh, ctx);
    if (ctx.options != nullptr && mesh.positions.size() > lim.max_vertices)
        return make_error(ErrorCode::LimitExceeded,
                          "STL mesh has " + std::to_string(mesh.positions.size()) +
                              " vertices, over the limit of " + std::to_string(lim.max_vertices) +
                              " (raise it with --max-vertices)",
                          ctx.at());
    if (count > 0) {
        std::vector<std::uint32_t> face_of(3 * std::size_t{count});
        for (std::size_t c = 0; c < face_of.size(); ++c)
            face_of[c] = static_cast<std::uint32_t>(c / 3);
        mesh.attributes.push_back(channel_like_draco("NORMAL", AttributeKind::Normal, 3,
                                                     std::move(normals), mesh.indices, face_of,
                                                     face_of, mesh.positions.size()));
    }
    return mesh;
}

class AsciiStl {
public:
    AsciiStl(std::span<const std::uint8_t> bytes, const ReadContext& ctx, const Limits& lim)
        : p_(reinterpret_cast<const char*>(bytes.data())),
          end_(p_ + bytes.size()),
          line_start_(p_),
          ctx_(ctx),
          lim_(lim) {}

    Result<Mesh> run() {
        std::vector<Vec3f> corners;
        std::size_t dropped = 0;
        std::string_view w = word();
        if (w != "solid") return error("ASCII STL must start with 'solid'");
        skip_line();  // the solid's name
        while (true) {
            w = word();
            if (w.empty()) break;  // end of input (a missing endsolid is accepted)
            if (w == "endsolid") {
                skip_line();
                continue;
            }
            if (w == "solid") {
                skip_line();
                continue;
            }
            if (w != "facet") return error("'facet' or 'endsolid' expected");
            float n[3];
            if (word() != "normal") return error("'normal' expected after 'facet'");
            MESHPOST_TRY(numbers(n));
            if (word() != "outer" || word() != "loop") return error("'outer loop' expected");
            Vec3f v[3];
            for (Vec3f& x : v) {
                if (word() != "vertex") return error("'vertex' expected (3 per facet)");
                float c[3];
                MESHPOST_TRY(numbers(c));
                x = {c[0], c[1], c[2]};
            }
            if (word() != "endloop") return error("'endloop' expected after 3 vertices");
            if (word() != "endfacet") return error("'endfacet' expected");
            if (corners.size() / 3 >= lim_.max_faces)
                return limit_error(corners.size() / 3 + 1, lim_.max_faces, where());
            corners.insert(corners.end(), {v[0], v[1], v[2]});
        }
        Mesh mesh;
        weld(corners, mesh, ctx_);
        // A triangle with a repeated vertex is dropped, as OpenMesh's reader did.
        std::size_t out = 0;
        for (std::size_t f = 0; f < mesh.indices.size() / 3; ++f) {
            const std::uint32_t a = mesh.indices[3 * f], b = mesh.indices[3 * f + 1],
                                c = mesh.indices[3 * f + 2];
            if (a == b || b == c || a == c) {
                ++dropped;
                continue;
            }
            mesh.indices[out++] = a;
            mesh.indices[out++] = b;
            mesh.indices[out++] = c;
        }
        mesh.indices.resize(out);
        if (dropped > 0)
            ctx_.report(Diagnostic::Kind::Repair,
                        "dropped " + std::to_string(dropped) +
                            " ASCII STL triangles with a repeated vertex");
        if (mesh.positions.size() > lim_.max_vertices)
            return make_error(ErrorCode::LimitExceeded,
                              "STL mesh has " + std::to_string(mesh.positions.size()) +
                                  " vertices, over the limit of " +
                                  std::to_string(lim_.max_vertices) +
                                  " (raise it with --max-vertices)",
                              ctx_.at());
        return mesh;
    }

private:
    SourceLocation where() const {
        return ctx_.at(line_, static_cast<std::uint32_t>(p_ - line_start_ + 1));
    }
    Error error(const std::string& msg) const {
        return make_error(ErrorCode::Parse, "ASCII STL: " + msg, where());
    }
    void skip_space() {
        while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n' ||
                             *p_ == '\f' || *p_ == '\v')) {
            if (*p_ == '\n') {
                ++line_;
                line_start_ = p_ + 1;
            }
            ++p_;
        }
    }
    std::string_view word() {
        skip_space();
        const char* b = p_;
        while (p_ < end_ && !(*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n' ||
                              *p_ == '\f' || *p_ == '\v'))
            ++p_;
        if (p_ == b) return {};
        return {b, static_cast<std::size_t>(p_ - b)};
    }
    void skip_line() {
        while (p_ < end_ && *p_ != '\n') ++p_;
    }
    Status numbers(float* out) {
        for (int i = 0; i < 3; ++i) {
            skip_space();
            const char* q = p_ < end_ && *p_ == '+' ? p_ + 1 : p_;
            auto r = std::from_chars(q, end_, out[i]);
            if (r.ec == std::errc::result_out_of_range) {
                double d = 0;
                r = std::from_chars(q, end_, d);
                out[i] = static_cast<float>(d);
            }
            if (r.ec != std::errc() || (r.ptr < end_ && !(*r.ptr == ' ' || *r.ptr == '\t' ||
                                                          *r.ptr == '\r' || *r.ptr == '\n')))
                return error("3 numbers expected");
            if (!std::isfinite(out[i])) return error("not a finite number");
            p_ = r.ptr;
        }
        return Ok{};
    }

    const char* p_;
    const char* end_;
    const char* line_start_;
    std::uint32_t line_ = 1;
    const ReadContext& ctx_;
    const Limits lim_;
};

}  // namespace

bool is_ascii_stl(std::span<const std::uint8_t> bytes) {
    const std::string_view head(reinterpret_cast<const char*>(bytes.data()),
                                std::min<std::size_t>(bytes.size(), 512));
    return head.starts_with("solid") && head.find("facet") != std::string_view::npos;
}

Result<Mesh> read_stl(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    const Limits lim = ctx.options != nullptr ? ctx.options->limits : Limits{};
    if (is_ascii_stl(bytes)) {
        AsciiStl parser(bytes, ctx, lim);
        return parser.run();
    }
    return read_binary_stl(bytes, ctx, lim);
}

}  // namespace meshpost::detail
