// SPDX-License-Identifier: Apache-2.0
// Wavefront OBJ reader (ROBUSTNESS.md N1, limits; OBJ rows of fixtures/bad): one
// pass over the bytes, numbers by std::from_chars (correctly rounded, locale-free),
// and the Mesh that Draco's ObjDecoder (1.5.5, deduplication off) + mesh_from_draco
// gave: every "v" a vertex in file order, fan triangles (v0, vi, vi+1), TEXCOORD_0
// and NORMAL built like mesh_from_draco (channel_like_draco), a corner without a
// vt/vn index using value 0 when the file has such values, and usemtl / o numbered
// in first-use order as Generic channels (_GENERIC_0, _GENERIC_1).
// Deliberate differences, all on files the old path read wrongly or refused: index
// overflow, index 0, NaN/Inf, polygons over 8 corners (fine up to the polygon
// limit), "v\t", "vt u" without v (v = 0), and a "#" comment after a face; Draco's
// own float parser could be one ulp off the correctly rounded value, ours is not.
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "io/mesh_formats/readers.h"

namespace meshpost::detail {
namespace {

constexpr std::uint32_t kNone = 0xffffffffu;

bool is_blank(char c) { return c == ' ' || c == '\t'; }
bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}
bool ends_token(const char* p, const char* end) { return p == end || is_space(*p) || *p == '#'; }

// An index that must be checked against a total known only at the end: a positive
// one past the values defined so far, or a relative one before the first (an error
// unless the channel turns out to be absent, which Draco ignored).
struct Pending {
    std::int64_t index;
    std::uint64_t so_far;
    std::uint32_t line, column;
    int channel;  // 0 position, 1 texture coordinate, 2 normal
};

class ObjParser {
public:
    ObjParser(std::span<const std::uint8_t> bytes, const ReadContext& ctx)
        : p_(reinterpret_cast<const char*>(bytes.data())),
          end_(p_ + bytes.size()),
          line_start_(p_),
          ctx_(ctx),
          limits_(ctx.options != nullptr ? ctx.options->limits : Limits{}) {}

    Result<Mesh> run();

private:
    Error error(const char* at, const std::string& msg, ErrorCode code = ErrorCode::Parse) const {
        return make_error(code, "OBJ: " + msg,
                          ctx_.at(line_, static_cast<std::uint32_t>(at - line_start_ + 1)));
    }
    void skip_line() {
        if (p_ >= end_) return;
        const void* nl = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
        p_ = nl == nullptr ? end_ : static_cast<const char*>(nl);
    }
    Status floats(float* out, int n, int required, const char* what);
    Status face();
    Status index(std::int64_t& out);
    Status corner(int channel, std::int64_t raw, const char* at, std::uint32_t& out);
    std::string name_to_eol();

    const char* p_;
    const char* end_;
    const char* line_start_;
    std::uint32_t line_ = 1;
    const ReadContext& ctx_;
    const Limits limits_;

    std::vector<Vec3f> positions_;
    std::vector<float> tex_, nrm_;
    std::vector<std::uint32_t> indices_, tex_idx_, nrm_idx_;
    bool has_tex_idx_ = false, has_nrm_idx_ = false;
    std::vector<std::uint32_t> face_material_, face_object_;
    std::unordered_map<std::string, std::uint32_t> materials_, objects_;
    std::uint32_t material_ = 0, object_ = 0;
    std::vector<Pending> pending_;
    std::vector<std::uint32_t> poly_v_, poly_t_, poly_n_;
};

Status ObjParser::floats(float* out, int n, int required, const char* what) {
    for (int i = 0; i < n; ++i) {
        while (p_ < end_ && is_blank(*p_)) ++p_;
        if (i >= required && (p_ == end_ || is_space(*p_) || *p_ == '#')) {
            for (; i < n; ++i) out[i] = 0.0f;
            break;
        }
        const char* at = p_;
        const char* q = p_;
        if (q < end_ && *q == '+') ++q;
        auto r = std::from_chars(q, end_, out[i]);
        if (r.ec == std::errc::result_out_of_range) {
            // Under- or overflow of float: as a double, then rounded (0, or infinite).
            double d = 0;
            r = std::from_chars(q, end_, d);
            if (r.ec == std::errc::result_out_of_range)
                return error(at, std::string(what) + ": out of range, not a finite number");
            out[i] = static_cast<float>(d);
        }
        if (r.ec != std::errc() && q < end_ &&
            (*q == 'n' || *q == 'N' || *q == 'i' || *q == 'I' || *q == '-'))
            return error(at, std::string(what) + ": not a finite number");
        if (r.ec != std::errc() || (q != p_ && q < end_ && *q == '-'))
            return error(at,
                         std::string(what) + ": " + std::to_string(required) + " numbers expected");
        if (!std::isfinite(out[i])) return error(at, std::string(what) + ": not a finite number");
        p_ = r.ptr;
        if (i + 1 < n && !ends_token(p_, end_))
            return error(p_, std::string(what) + ": unexpected character after a number");
    }
    skip_line();  // like Draco: a w, or colours after x y z, are ignored
    return Ok{};
}

Status ObjParser::index(std::int64_t& out) {
    const char* q = p_;
    bool negative = false;
    if (q < end_ && (*q == '-' || *q == '+')) negative = *q++ == '-';
    std::uint64_t v = 0;
    const char* digits = q;
    while (q < end_ && *q >= '0' && *q <= '9') {
        v = v * 10 + static_cast<std::uint64_t>(*q++ - '0');
        if (v > 0xffffffffull) return error(p_, "face index out of range");
    }
    if (q == digits) return error(p_, "face entry: an index expected (v, v/vt, v//vn or v/vt/vn)");
    if (v == 0) return error(p_, "face index 0 (OBJ indices start at 1)");
    out = negative ? -static_cast<std::int64_t>(v) : static_cast<std::int64_t>(v);
    p_ = q;
    return Ok{};
}

// raw (1-based or relative) -> 0-based, against the values defined so far.
Status ObjParser::corner(int channel, std::int64_t raw, const char* at, std::uint32_t& out) {
    const std::uint64_t so_far = channel == 0   ? positions_.size()
                                 : channel == 1 ? tex_.size() / 2
                                                : nrm_.size() / 3;
    const auto column = static_cast<std::uint32_t>(at - line_start_ + 1);
    if (raw > 0) {
        out = static_cast<std::uint32_t>(raw - 1);
        if (static_cast<std::uint64_t>(raw) > so_far)
            pending_.push_back(Pending{raw, so_far, line_, column, channel});
        return Ok{};
    }
    const std::uint64_t back = static_cast<std::uint64_t>(-raw);
    if (back <= so_far) {
        out = static_cast<std::uint32_t>(so_far - back);
        return Ok{};
    }
    if (channel == 0)
        return error(at, "face vertex index " + std::to_string(raw) +
                             " reaches before the first of the " + std::to_string(so_far) +
                             " vertices defined so far");
    pending_.push_back(Pending{raw, so_far, line_, column, channel});
    out = 0;
    return Ok{};
}

Status ObjParser::face() {
    poly_v_.clear();
    poly_t_.clear();
    poly_n_.clear();
    bool any_t = false, any_n = false;
    const char* first = p_;
    while (true) {
        while (p_ < end_ && is_blank(*p_)) ++p_;
        if (p_ == end_ || *p_ == '\n' || *p_ == '\r' || *p_ == '#' || *p_ == '\f' || *p_ == '\v')
            break;
        const char* at = p_;
        std::int64_t raw = 0;
        std::uint32_t v = 0, t = kNone, n = kNone;
        MESHPOST_TRY(index(raw));
        MESHPOST_TRY(corner(0, raw, at, v));
        if (p_ < end_ && *p_ == '/') {
            ++p_;
            if (p_ < end_ && *p_ != '/') {
                const char* tat = p_;
                MESHPOST_TRY(index(raw));
                MESHPOST_TRY(corner(1, raw, tat, t));
                any_t = true;
            }
            if (p_ < end_ && *p_ == '/') {
                ++p_;
                const char* nat = p_;
                MESHPOST_TRY(index(raw));
                MESHPOST_TRY(corner(2, raw, nat, n));
                any_n = true;
            }
        }
        if (!ends_token(p_, end_))
            return error(p_, "face entry: unexpected character (v, v/vt, v//vn or v/vt/vn)");
        if (poly_v_.size() >= limits_.max_polygon_size)
            return error(at,
                         "face has more than " + std::to_string(limits_.max_polygon_size) +
                             " vertices (the polygon limit)",
                         ErrorCode::LimitExceeded);
        poly_v_.push_back(v);
        poly_t_.push_back(t);
        poly_n_.push_back(n);
    }
    const std::size_t k = poly_v_.size();
    if (k < 3)
        return error(first, "face has " + std::to_string(k) + " vertices, at least 3 needed");
    const std::size_t before = indices_.size();
    if ((before / 3) + (k - 2) > limits_.max_faces)
        return error(first,
                     "more than " + std::to_string(limits_.max_faces) +
                         " triangles, over the limit (raise it with --max-faces)",
                     ErrorCode::LimitExceeded);
    if (any_t && !has_tex_idx_) {
        tex_idx_.assign(before, kNone);
        has_tex_idx_ = true;
    }
    if (any_n && !has_nrm_idx_) {
        nrm_idx_.assign(before, kNone);
        has_nrm_idx_ = true;
    }
    for (std::size_t i = 1; i + 1 < k; ++i) {
        for (const std::size_t c : {std::size_t{0}, i, i + 1}) {
            indices_.push_back(poly_v_[c]);
            if (has_tex_idx_) tex_idx_.push_back(poly_t_[c]);
            if (has_nrm_idx_) nrm_idx_.push_back(poly_n_[c]);
        }
        if (!materials_.empty()) face_material_.push_back(material_);
        if (!objects_.empty()) face_object_.push_back(object_);
    }
    return Ok{};
}

std::string ObjParser::name_to_eol() {
    while (p_ < end_ && is_blank(*p_)) ++p_;
    const char* b = p_;
    skip_line();
    const char* e = p_;
    while (e > b && is_space(e[-1])) --e;
    return std::string(b, e);
}

Result<Mesh> ObjParser::run() {
    while (true) {
        // Between statements: white space and new lines.
        while (p_ < end_ && is_space(*p_)) {
            if (*p_ == '\n') {
                ++line_;
                line_start_ = p_ + 1;
            }
            ++p_;
        }
        if (p_ == end_) break;
        const char c0 = *p_;
        const char c1 = p_ + 1 < end_ ? p_[1] : '\0';
        if (c0 == 'v' && is_blank(c1)) {
            p_ += 2;
            float xyz[3];
            MESHPOST_TRY(floats(xyz, 3, 3, "vertex"));
            if (positions_.size() >= limits_.max_vertices)
                return error(line_start_,
                             "more than " + std::to_string(limits_.max_vertices) +
                                 " vertices, over the limit (raise it with --max-vertices)",
                             ErrorCode::LimitExceeded);
            positions_.push_back({xyz[0], xyz[1], xyz[2]});
        } else if (c0 == 'f' && is_blank(c1)) {
            ++p_;
            MESHPOST_TRY(face());
            skip_line();
        } else if (c0 == 'v' && c1 == 't' && p_ + 2 < end_ && is_blank(p_[2])) {
            p_ += 2;
            float uv[2];
            MESHPOST_TRY(floats(uv, 2, 1, "texture coordinate"));
            tex_.insert(tex_.end(), {uv[0], uv[1]});
        } else if (c0 == 'v' && c1 == 'n' && p_ + 2 < end_ && is_blank(p_[2])) {
            p_ += 2;
            float n[3];
            MESHPOST_TRY(floats(n, 3, 3, "normal"));
            nrm_.insert(nrm_.end(), {n[0], n[1], n[2]});
        } else if (static_cast<std::size_t>(end_ - p_) > 6 && std::memcmp(p_, "usemtl", 6) == 0 &&
                   is_blank(p_[6])) {
            p_ += 6;
            const std::string name = name_to_eol();
            if (name.empty()) continue;
            if (materials_.empty()) face_material_.assign(indices_.size() / 3, 0);
            const auto it = materials_.try_emplace(name, materials_.size()).first;
            material_ = it->second;
        } else if (c0 == 'o' && c1 == ' ') {
            ++p_;
            while (p_ < end_ && is_blank(*p_)) ++p_;
            const char* b = p_;
            while (p_ < end_ && !is_space(*p_)) ++p_;
            const std::string name(b, p_);
            skip_line();
            if (name.empty()) continue;
            if (objects_.empty()) face_object_.assign(indices_.size() / 3, 0);
            const auto it = objects_.try_emplace(name, objects_.size()).first;
            object_ = it->second;
        } else {
            skip_line();  // comments, g, s, mtllib, vp, l, p, ...
        }
    }
    const std::uint64_t totals[3] = {positions_.size(), tex_.size() / 2, nrm_.size() / 3};
    static const char* const kWhat[3] = {"vertex", "texture coordinate", "normal"};
    static const char* const kPlural[3] = {"vertices", "texture coordinates", "normals"};
    for (const Pending& q : pending_) {
        const std::uint64_t total = totals[q.channel];
        if (q.channel > 0 && total == 0) continue;  // no such values: the index is ignored
        if (q.index > 0 && static_cast<std::uint64_t>(q.index) <= total) continue;
        return make_error(
            ErrorCode::Parse,
            "OBJ face " + std::string(kWhat[q.channel]) + " index " + std::to_string(q.index) +
                (q.index > 0 ? " is past the " + std::to_string(total) + " " + kPlural[q.channel] +
                                   " in the file"
                             : " reaches before the first of the " + std::to_string(q.so_far) +
                                   " " + kPlural[q.channel] + " defined so far"),
            ctx_.at(q.line, q.column));
    }
    Mesh mesh;
    const std::size_t corners = indices_.size();
    if (corners == 0 && positions_.empty())
        return make_error(ErrorCode::Parse, "OBJ: no vertices and no faces", ctx_.at());
    auto channel = [&](std::vector<float> values, std::vector<std::uint32_t>& idx, int comps,
                       const char* name, AttributeKind kind) {
        if (idx.empty()) idx.assign(corners, 0);
        idx.resize(corners, kNone);
        for (std::uint32_t& i : idx)
            if (i == kNone) i = 0;
        mesh.attributes.push_back(channel_like_draco(name, kind, comps, std::move(values), indices_,
                                                     idx, idx, positions_.size()));
    };
    if (corners > 0) {
        if (!tex_.empty())
            channel(std::move(tex_), tex_idx_, 2, "TEXCOORD_0", AttributeKind::TexCoord);
        if (!nrm_.empty()) channel(std::move(nrm_), nrm_idx_, 3, "NORMAL", AttributeKind::Normal);
        int generic = 0;
        auto numbered = [&](std::size_t count, const std::vector<std::uint32_t>& per_face) {
            std::vector<float> values(count);
            for (std::size_t i = 0; i < count; ++i) values[i] = static_cast<float>(i);
            std::vector<std::uint32_t> idx(corners);
            for (std::size_t c = 0; c < corners; ++c) idx[c] = per_face[c / 3];
            mesh.attributes.push_back(
                channel_like_draco("_GENERIC_" + std::to_string(generic++), AttributeKind::Generic,
                                   1, std::move(values), indices_, idx, idx, positions_.size()));
        };
        if (!materials_.empty()) numbered(materials_.size(), face_material_);
        if (!objects_.empty()) numbered(objects_.size(), face_object_);
    }
    mesh.positions = std::move(positions_);
    mesh.indices = std::move(indices_);
    return mesh;
}

}  // namespace

Result<Mesh> read_obj(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    ObjParser parser(bytes, ctx);
    return parser.run();
}

}  // namespace meshpost::detail
