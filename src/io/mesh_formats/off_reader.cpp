// SPDX-License-Identifier: Apache-2.0
// OFF reader (ASCII [ST][C][N]OFF; ROBUSTNESS.md limits, N1), without OpenMesh: the
// positions and faces the former OpenMesh path gave, plus the NOFF normals and COFF
// colours, which that path lost (tests/io/mesh_formats/off_stl_test.cpp). Comments (#) and blank
// lines are skipped; the counts follow the keyword on its line or on the next; each vertex line
// gives x y z, then nx ny nz (N) and a colour r g b [a] (C: integers 0-255, or fractions when
// written with a point; COLOR_0 = value / 255 as OpenMesh stored bytes); texture coordinates (ST)
// are not read. Faces: a count (3 to the polygon limit) and that many indices below the vertex
// count (colours after them are ignored), fan-triangulated (v0, vi, vi+1). Binary OFF and 4OFF/nOFF
// are refused.
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "io/mesh_formats/readers.h"

namespace meshpost::detail {
namespace {

bool blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

class OffParser {
public:
    OffParser(std::span<const std::uint8_t> bytes, const ReadContext& ctx)
        : p_(reinterpret_cast<const char*>(bytes.data())),
          end_(p_ + bytes.size()),
          ctx_(ctx),
          lim_(ctx.options != nullptr ? ctx.options->limits : Limits{}) {}

    Result<Mesh> run();

private:
    // The next line with content (comment cut, white space trimmed).
    bool next_line(std::string_view& out) {
        while (p_ < end_) {
            const void* nl = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
            const char* e = nl == nullptr ? end_ : static_cast<const char*>(nl);
            std::string_view l(p_, static_cast<std::size_t>(e - p_));
            p_ = e < end_ ? e + 1 : end_;
            ++line_;
            if (const auto hash = l.find('#'); hash != std::string_view::npos)
                l = l.substr(0, hash);
            while (!l.empty() && blank(l.front())) l.remove_prefix(1);
            while (!l.empty() && blank(l.back())) l.remove_suffix(1);
            if (!l.empty()) {
                out = l;
                return true;
            }
        }
        return false;
    }
    static std::string_view token(std::string_view& l) {
        while (!l.empty() && blank(l.front())) l.remove_prefix(1);
        std::size_t n = 0;
        while (n < l.size() && !blank(l[n])) ++n;
        const std::string_view t = l.substr(0, n);
        l.remove_prefix(n);
        return t;
    }
    static bool integer(std::string_view t, std::int64_t& v) {
        const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
        return !t.empty() && r.ec == std::errc() && r.ptr == t.data() + t.size();
    }
    static bool real(std::string_view t, float& v) {
        if (!t.empty() && t.front() == '+') t.remove_prefix(1);
        auto r = std::from_chars(t.data(), t.data() + t.size(), v);
        if (r.ec == std::errc::result_out_of_range) {
            double d = 0;
            r = std::from_chars(t.data(), t.data() + t.size(), d);
            v = static_cast<float>(d);
        }
        return !t.empty() && r.ec == std::errc() && r.ptr == t.data() + t.size();
    }
    Error err(const std::string& msg, ErrorCode code = ErrorCode::Parse) const {
        return make_error(code, "OFF: " + msg, ctx_.at(line_));
    }

    const char* p_;
    const char* end_;
    std::uint32_t line_ = 0;
    const ReadContext& ctx_;
    const Limits lim_;
};

Result<Mesh> OffParser::run() {
    std::string_view l;
    if (!next_line(l)) return err("empty file");
    std::string_view rest = l;
    const std::string_view key = token(rest);
    if (key.find("OFF") == std::string_view::npos) return err("missing OFF header");
    if (l.find("BINARY") != std::string_view::npos)
        return make_error(ErrorCode::Unsupported, "binary OFF is not supported", ctx_.at(line_));
    if (key.find('4') != std::string_view::npos || key.starts_with("n"))
        return make_error(ErrorCode::Unsupported, "4OFF/nOFF variants are not supported",
                          ctx_.at(line_));
    std::string_view k = key;
    const bool st = k.starts_with("ST");
    if (st) k.remove_prefix(2);
    const bool has_color = k.starts_with("C");
    if (has_color) k.remove_prefix(1);
    const bool has_normal = k.starts_with("N");
    if (has_normal) k.remove_prefix(1);
    if (k != "OFF")
        return err("'" + std::string(key.substr(0, 40)) + "' is not an OFF header keyword");
    std::int64_t counts[3] = {0, 0, 0};
    int ncounts = 0;
    auto read_counts = [&](std::string_view s) {
        ncounts = 0;
        while (ncounts < 3) {
            const std::string_view t = token(s);
            if (t.empty()) break;
            if (!integer(t, counts[ncounts])) return false;
            ++ncounts;
        }
        return true;
    };
    if (!read_counts(rest) || ncounts == 0) {
        if (!next_line(l) || !read_counts(l)) return err("bad vertex/face counts");
    }
    if (ncounts < 2 || counts[0] < 0 || counts[1] < 0) return err("bad vertex/face counts");
    const auto nv = static_cast<std::uint64_t>(counts[0]);
    const auto nf = static_cast<std::uint64_t>(counts[1]);
    if (nv > lim_.max_vertices)
        return err("declares " + std::to_string(nv) + " vertices, over the limit of " +
                       std::to_string(lim_.max_vertices) + " (raise it with --max-vertices)",
                   ErrorCode::LimitExceeded);
    if (nf > lim_.max_faces)
        return err("declares " + std::to_string(nf) + " faces, over the limit of " +
                       std::to_string(lim_.max_faces) + " (raise it with --max-faces)",
                   ErrorCode::LimitExceeded);
    // Each vertex line needs at least 6 bytes ("0 0 0\n"): nothing is reserved for
    // counts the file cannot hold.
    const auto left = static_cast<std::uint64_t>(end_ - p_);
    Mesh mesh;
    if (nv <= left / 6) mesh.positions.reserve(static_cast<std::size_t>(nv));
    std::vector<float> normals, colors;
    std::uint64_t polygons = 0;
    for (std::uint64_t i = 0; i < nv; ++i) {
        if (!next_line(l))
            return err("truncated: " + std::to_string(i) + " of " + std::to_string(nv) +
                       " vertices");
        float c[3];
        for (float& x : c)
            if (!real(token(l), x))
                return err("vertex " + std::to_string(i) + ": three coordinates expected");
        if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
            return err("vertex " + std::to_string(i) + " is not finite");
        mesh.positions.push_back({c[0], c[1], c[2]});
        if (has_normal) {
            float n[3];
            for (float& x : n)
                if (!real(token(l), x))
                    return err("vertex " + std::to_string(i) + ": a normal (3 numbers) expected");
            normals.insert(normals.end(), {n[0], n[1], n[2]});
        }
        if (has_color) {
            const std::string_view t[3] = {token(l), token(l), token(l)};
            for (const std::string_view s : t) {
                float f = 0;
                if (!real(s, f) || !std::isfinite(f))
                    return err("vertex " + std::to_string(i) + ": a colour (r g b) expected");
                const bool fraction = s.find_first_of(".eE") != std::string_view::npos;
                const float byte = fraction ? std::round(f * 255.0f) : f;
                colors.push_back(std::clamp(byte, 0.0f, 255.0f) / 255.0f);
            }
        }
    }
    if (nf <= left / 6) mesh.indices.reserve(static_cast<std::size_t>(3 * nf));
    std::vector<std::uint32_t> poly;
    for (std::uint64_t f = 0; f < nf; ++f) {
        if (!next_line(l))
            return err("truncated: " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
        std::int64_t n = 0;
        if (!integer(token(l), n)) return err("face " + std::to_string(f) + ": no vertex count");
        if (n < 3 || static_cast<std::uint64_t>(n) > lim_.max_polygon_size)
            return err("face " + std::to_string(f) + " has " + std::to_string(n) +
                       " vertices (3.." + std::to_string(lim_.max_polygon_size) + " allowed)");
        poly.clear();
        for (std::int64_t j = 0; j < n; ++j) {
            std::int64_t v = 0;
            const std::string_view t = token(l);
            if (t.empty())
                return err("face " + std::to_string(f) + " lists fewer than " + std::to_string(n) +
                           " vertex indices");
            if (!integer(t, v)) return err("face " + std::to_string(f) + ": an index expected");
            if (v < 0 || static_cast<std::uint64_t>(v) >= nv)
                return err("face " + std::to_string(f) + " index " + std::to_string(v) +
                           " is past the " + std::to_string(nv) + " vertices");
            poly.push_back(static_cast<std::uint32_t>(v));
        }
        if (n > 3) ++polygons;
        if (mesh.indices.size() / 3 + poly.size() - 2 > lim_.max_faces)
            return err("more than " + std::to_string(lim_.max_faces) +
                           " triangles (raise it with --max-faces)",
                       ErrorCode::LimitExceeded);
        for (std::size_t j = 1; j + 1 < poly.size(); ++j)
            mesh.indices.insert(mesh.indices.end(), {poly[0], poly[j], poly[j + 1]});
    }
    if (polygons > 0)
        ctx_.report(Diagnostic::Kind::Note,
                    std::to_string(polygons) +
                        " OFF polygons with more than 3 vertices were fan-triangulated");
    if (has_normal)
        mesh.attributes.push_back(AttributeChannel{
            "NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, std::move(normals), {}});
    if (has_color)
        mesh.attributes.push_back(AttributeChannel{
            "COLOR_0", AttributeKind::Color, Binding::PerVertex, 3, std::move(colors), {}});
    (void)st;
    return mesh;
}

}  // namespace

Result<Mesh> read_off(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    OffParser parser(bytes, ctx);
    return parser.run();
}

}  // namespace meshpost::detail
