// SPDX-License-Identifier: Apache-2.0
// IndexedFaceSet -> Mesh (VRML97 6.23, X3D 13.3.6). Faces are listed in
// coordIndex separated by -1; a missing final -1 is valid; `ccw FALSE` faces are
// reversed here so every face is counter-clockwise inside meshpost.
#include "io/x3d/ifs_builder.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace meshpost::detail {
namespace {

struct Polygon {
    std::size_t begin = 0, end = 0;  // positions in coord_index
};

std::string quoted_name(const std::string& type, const std::string& name) {
    return name.empty() ? type : type + " \"" + name + "\"";
}

SourceLocation locate(const IfsInput& in, std::string_view field, std::size_t i) {
    if (in.locate) return in.locate(field, i);
    return in.where;
}

const char* index_field(const IfsChannel& ch, const IfsInput& in) {
    if (&ch == &in.normal) return "normalIndex";
    if (&ch == &in.color) return "colorIndex";
    return "texCoordIndex";
}

const char* value_word(const IfsChannel& ch, const IfsInput& in) {
    if (&ch == &in.normal) return "vectors";
    if (&ch == &in.color) return "colors";
    return "points";
}

// Checks a channel against the face structure of coordIndex (ROBUSTNESS.md V17).
Status check_channel(const IfsInput& in, const IfsChannel& ch, const std::vector<Polygon>& polygons,
                     std::size_t polygon_count) {
    const std::size_t count = ch.values.size() / ch.components;
    const char* field = index_field(ch, in);
    const std::string node = quoted_name(ch.node_type, ch.node_name);
    if (ch.per_vertex) {
        if (!ch.index.empty()) {
            for (std::size_t i = 0; i < in.coord_index.size(); ++i) {
                const bool separator = in.coord_index[i] == -1;
                if (i >= ch.index.size()) {
                    if (separator) continue;
                    return make_error(ErrorCode::Parse,
                                      std::string(field) + " has " +
                                          std::to_string(ch.index.size()) +
                                          " entries, fewer than the " +
                                          std::to_string(in.coord_index.size()) + " of coordIndex",
                                      locate(in, field, ch.index.size() - 1));
                }
                const std::int32_t v = ch.index[i];
                if (separator) {
                    if (v != -1)
                        return make_error(ErrorCode::Parse,
                                          std::string(field) + "[" + std::to_string(i) +
                                              "] = " + std::to_string(v) +
                                              " where coordIndex ends a face with -1 (the face "
                                              "structures of the two fields differ)",
                                          locate(in, field, i));
                    continue;
                }
                if (v < 0)
                    return make_error(ErrorCode::Parse,
                                      std::string(field) + "[" + std::to_string(i) + "] = " +
                                          std::to_string(v) + " inside a face of coordIndex",
                                      locate(in, field, i));
                if (static_cast<std::size_t>(v) >= count)
                    return make_error(ErrorCode::Parse,
                                      std::string(field) + "[" + std::to_string(i) +
                                          "] = " + std::to_string(v) + " is past the " +
                                          std::to_string(count) + " " + value_word(ch, in) +
                                          " of " + node,
                                      locate(in, field, i));
            }
        } else if (count < in.points.size()) {
            // Values are taken by coordIndex: each referenced point needs one.
            for (const Polygon& p : polygons)
                for (std::size_t i = p.begin; i < p.end; ++i)
                    if (static_cast<std::size_t>(in.coord_index[i]) >= count)
                        return make_error(ErrorCode::Parse,
                                          "coordIndex[" + std::to_string(i) +
                                              "] = " + std::to_string(in.coord_index[i]) +
                                              " is past the " + std::to_string(count) + " " +
                                              value_word(ch, in) + " of " + node +
                                              " (used per vertex without " + field + ")",
                                          locate(in, "coordIndex", i));
        }
    } else {
        if (!ch.index.empty()) {
            if (ch.index.size() < polygon_count)
                return make_error(ErrorCode::Parse,
                                  std::string(field) + " has " + std::to_string(ch.index.size()) +
                                      " entries for " + std::to_string(polygon_count) +
                                      " faces (per face)",
                                  locate(in, field, ch.index.size() - 1));
            for (std::size_t f = 0; f < polygon_count; ++f) {
                const std::int32_t v = ch.index[f];
                if (v < 0 || static_cast<std::size_t>(v) >= count)
                    return make_error(ErrorCode::Parse,
                                      std::string(field) + "[" + std::to_string(f) +
                                          "] = " + std::to_string(v) + " is past the " +
                                          std::to_string(count) + " " + value_word(ch, in) +
                                          " of " + node + " (per face)",
                                      locate(in, field, f));
            }
        } else if (count < polygon_count) {
            return make_error(ErrorCode::Parse,
                              node + " has " + std::to_string(count) + " " + value_word(ch, in) +
                                  " for " + std::to_string(polygon_count) +
                                  " faces (per face, no " + field + ")",
                              in.where);
        }
    }
    return Ok{};
}

double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

}  // namespace

bool triangulate_polygon(const std::vector<Vec3f>& points,
                         const std::vector<std::uint32_t>& corners, bool convex,
                         std::vector<std::uint32_t>& out) {
    const std::size_t n = corners.size();
    auto fan = [&](const std::vector<std::uint32_t>& ring) {
        for (std::size_t k = 1; k + 1 < ring.size(); ++k) {
            out.push_back(ring[0]);
            out.push_back(ring[k]);
            out.push_back(ring[k + 1]);
        }
    };
    std::vector<std::uint32_t> ring(n);
    for (std::size_t k = 0; k < n; ++k) ring[k] = static_cast<std::uint32_t>(k);
    if (convex || n == 3) {
        fan(ring);
        return true;
    }
    // Project on the plane of the Newell normal, then clip ears in 2D.
    double nx = 0, ny = 0, nz = 0;
    for (std::size_t k = 0; k < n; ++k) {
        const Vec3f& a = points[corners[k]];
        const Vec3f& b = points[corners[(k + 1) % n]];
        nx += (double(a.y) - b.y) * (double(a.z) + b.z);
        ny += (double(a.z) - b.z) * (double(a.x) + b.x);
        nz += (double(a.x) - b.x) * (double(a.y) + b.y);
    }
    const double ax = std::abs(nx), ay = std::abs(ny), az = std::abs(nz);
    if (ax + ay + az == 0 || !std::isfinite(ax + ay + az)) {
        fan(ring);
        return false;
    }
    std::vector<double> u(n), v(n);
    for (std::size_t k = 0; k < n; ++k) {
        const Vec3f& p = points[corners[k]];
        if (az >= ax && az >= ay)
            u[k] = p.x, v[k] = p.y;
        else if (ax >= ay)
            u[k] = p.y, v[k] = p.z;
        else
            u[k] = p.z, v[k] = p.x;
    }
    double area = 0;
    for (std::size_t k = 0; k < n; ++k) area += cross2(u[k], v[k], u[(k + 1) % n], v[(k + 1) % n]);
    const double sign = area >= 0 ? 1.0 : -1.0;
    auto is_convex = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        return sign * cross2(u[b] - u[a], v[b] - v[a], u[c] - u[b], v[c] - v[b]) > 0;
    };
    auto inside = [&](std::uint32_t p, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        const double d1 = sign * cross2(u[b] - u[a], v[b] - v[a], u[p] - u[a], v[p] - v[a]);
        const double d2 = sign * cross2(u[c] - u[b], v[c] - v[b], u[p] - u[b], v[p] - v[b]);
        const double d3 = sign * cross2(u[a] - u[c], v[a] - v[c], u[p] - u[c], v[p] - v[c]);
        return d1 >= 0 && d2 >= 0 && d3 >= 0;
    };
    bool clean = true;
    std::size_t misses = 0;
    std::size_t i = 0;
    while (ring.size() > 3) {
        const std::size_t m = ring.size();
        const std::uint32_t a = ring[(i + m - 1) % m], b = ring[i % m], c = ring[(i + 1) % m];
        bool ear = is_convex(a, b, c);
        if (ear) {
            for (std::size_t k = 0; k < m && ear; ++k) {
                const std::uint32_t p = ring[k];
                if (p == a || p == b || p == c) continue;
                // Duplicated positions of the ear's corners do not block it.
                if ((u[p] == u[a] && v[p] == v[a]) || (u[p] == u[b] && v[p] == v[b]) ||
                    (u[p] == u[c] && v[p] == v[c]))
                    continue;
                if (inside(p, a, b, c)) ear = false;
            }
        }
        if (ear) {
            out.push_back(a);
            out.push_back(b);
            out.push_back(c);
            ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(i % m));
            misses = 0;
            if (i >= ring.size()) i = 0;
            continue;
        }
        if (++misses > m) {
            // Self-intersecting or degenerate remainder: fan it, and say so.
            clean = false;
            std::rotate(ring.begin(), ring.begin() + static_cast<std::ptrdiff_t>(i % m),
                        ring.end());
            fan(ring);
            return clean;
        }
        i = (i + 1) % m;
    }
    out.push_back(ring[0]);
    out.push_back(ring[1]);
    out.push_back(ring[2]);
    return clean;
}

Result<Mesh> build_ifs_mesh(const IfsInput& in, const ReadContext& ctx) {
    const Limits limits = ctx.options ? ctx.options->limits : Limits{};
    const std::size_t point_count = in.points.size();
    const std::string coord_node = quoted_name("Coordinate", in.coord_name);
    if (point_count > limits.max_vertices)
        return make_error(ErrorCode::LimitExceeded,
                          coord_node + " has " + std::to_string(point_count) +
                              " points, over the limit of " + std::to_string(limits.max_vertices) +
                              " (raise it with --max-vertices)",
                          in.where);

    // Split coordIndex into faces and check every index (ROBUSTNESS.md V16).
    std::vector<Polygon> polygons;
    std::size_t begin = 0;
    const std::size_t n_index = in.coord_index.size();
    for (std::size_t i = 0; i <= n_index; ++i) {
        if (i == n_index || in.coord_index[i] == -1) {
            if (i > begin) polygons.push_back({begin, i});
            begin = i + 1;
            continue;
        }
        const std::int32_t v = in.coord_index[i];
        if (v < 0)
            return make_error(ErrorCode::Parse,
                              "coordIndex[" + std::to_string(i) + "] = " + std::to_string(v) +
                                  " is negative (only -1 separates faces)",
                              locate(in, "coordIndex", i));
        if (static_cast<std::size_t>(v) >= point_count)
            return make_error(ErrorCode::Parse,
                              "coordIndex[" + std::to_string(i) + "] = " + std::to_string(v) +
                                  " is past the " + std::to_string(point_count) + " points of " +
                                  coord_node,
                              locate(in, "coordIndex", i));
        if (i - begin + 1 > limits.max_polygon_size)
            return make_error(ErrorCode::LimitExceeded,
                              "a face in coordIndex has more than " +
                                  std::to_string(limits.max_polygon_size) + " vertices",
                              locate(in, "coordIndex", i));
    }
    const std::size_t polygon_count = polygons.size();
    for (const IfsChannel* ch : {&in.normal, &in.color, &in.texcoord})
        if (ch->present) MESHPOST_TRY(check_channel(in, *ch, polygons, polygon_count));

    std::size_t triangle_count = 0;
    for (const Polygon& p : polygons)
        if (p.end - p.begin >= 3) triangle_count += p.end - p.begin - 2;
    if (triangle_count > limits.max_faces)
        return make_error(ErrorCode::LimitExceeded,
                          in.node_type + " has " + std::to_string(triangle_count) +
                              " triangles, over the limit of " + std::to_string(limits.max_faces) +
                              " (raise it with --max-faces)",
                          in.where);

    // Triangulate; `corner_of` keeps, per output corner, its position in coordIndex.
    std::vector<std::size_t> corner_of;
    std::vector<std::uint32_t> face_polygon;
    corner_of.reserve(3 * triangle_count);
    face_polygon.reserve(triangle_count);
    std::size_t dropped = 0, unclean = 0;
    std::vector<std::uint32_t> corners, local;
    for (std::size_t f = 0; f < polygon_count; ++f) {
        const Polygon& p = polygons[f];
        const std::size_t n = p.end - p.begin;
        if (n < 3) {
            ++dropped;
            continue;
        }
        corners.resize(n);
        std::vector<std::size_t> pos(n);
        for (std::size_t k = 0; k < n; ++k) {
            pos[k] = in.ccw ? p.begin + k : p.end - 1 - k;
            corners[k] = static_cast<std::uint32_t>(in.coord_index[pos[k]]);
        }
        local.clear();
        if (!triangulate_polygon(in.points, corners, in.convex, local)) ++unclean;
        for (std::size_t t = 0; t + 2 < local.size(); t += 3) {
            for (int k = 0; k < 3; ++k) corner_of.push_back(pos[local[t + k]]);
            face_polygon.push_back(static_cast<std::uint32_t>(f));
        }
    }
    if (dropped)
        ctx.report(Diagnostic::Kind::Repair,
                   std::to_string(dropped) + (dropped == 1 ? " face of " : " faces of ") +
                       in.node_type + " with fewer than 3 vertices dropped",
                   in.where);
    if (unclean)
        ctx.report(Diagnostic::Kind::Note,
                   std::to_string(unclean) +
                       (unclean == 1 ? " non-convex face of " : " non-convex faces of ") +
                       in.node_type + (unclean == 1 ? " is" : " are") +
                       " self-intersecting or degenerate; fan-triangulated",
                   in.where);

    Mesh mesh;
    mesh.positions = in.points;
    mesh.indices.reserve(corner_of.size());
    for (const std::size_t c : corner_of)
        mesh.indices.push_back(static_cast<std::uint32_t>(in.coord_index[c]));

    auto add_channel = [&](const IfsChannel& ch, const char* name, AttributeKind kind) {
        AttributeChannel out;
        out.name = name;
        out.kind = kind;
        out.components = ch.components;
        out.values = ch.values;
        const std::size_t count = ch.values.size() / ch.components;
        if (!ch.per_vertex) {
            out.binding = Binding::PerFace;
            out.indices.reserve(face_polygon.size());
            for (const std::uint32_t f : face_polygon)
                out.indices.push_back(ch.index.empty() ? f
                                                       : static_cast<std::uint32_t>(ch.index[f]));
        } else if (!ch.index.empty()) {
            out.binding = Binding::PerCorner;
            out.indices.reserve(corner_of.size());
            for (const std::size_t c : corner_of)
                out.indices.push_back(static_cast<std::uint32_t>(ch.index[c]));
        } else if (count == point_count) {
            out.binding = Binding::PerVertex;
        } else {
            // More (or, with unused points, fewer) values than points: keep them all,
            // selected per corner by coordIndex as the file says.
            out.binding = Binding::PerCorner;
            out.indices = mesh.indices;
        }
        mesh.attributes.push_back(std::move(out));
    };
    if (in.normal.present) add_channel(in.normal, "NORMAL", AttributeKind::Normal);
    if (in.color.present) add_channel(in.color, "COLOR_0", AttributeKind::Color);
    if (in.texcoord.present) add_channel(in.texcoord, "TEXCOORD_0", AttributeKind::TexCoord);
    return mesh;
}

bool is_grouping(std::string_view t) {
    return t == "Transform" || t == "Group" || t == "Collision" || t == "Anchor" ||
           t == "Billboard" || t == "Switch" || t == "LOD" || t == "StaticGroup";
}

bool is_hanim_group(std::string_view t) {
    return t == "HAnimHumanoid" || t == "HAnimJoint" || t == "HAnimSegment" || t == "HAnimSite";
}

std::string_view hanim_children_field(std::string_view t) {
    return t == "HAnimHumanoid" ? "skeleton" : "children";
}

bool is_mesh_geometry(std::string_view t) {
    return t == "IndexedFaceSet" || t == "IndexedTriangleSet" || t == "TriangleSet" ||
           t == "QuadSet" || t == "IndexedQuadSet" || t == "IndexedTriangleFanSet" ||
           t == "IndexedTriangleStripSet" || t == "TriangleFanSet" || t == "TriangleStripSet";
}

namespace {

void json_string(std::string& out, std::string_view s) {
    out += '"';
    for (const char ch : s) {
        const auto c = static_cast<unsigned char>(ch);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += ch;
        } else if (c < 0x20) {
            static const char kHex[] = "0123456789abcdef";
            out += "\\u00";
            out += kHex[c >> 4];
            out += kHex[c & 15];
        } else {
            out += ch;
        }
    }
    out += '"';
}

}  // namespace

std::string channel_defs_json(const IfsInput& in) {
    const std::pair<const char*, const IfsChannel*> channels[] = {
        {"normal", &in.normal}, {"color", &in.color}, {"texCoord", &in.texcoord}};
    std::string out;
    for (const auto& [field, ch] : channels) {
        if (!ch->present || ch->node_name.empty()) continue;
        out += out.empty() ? "{\"x3d_def\":{" : ",";
        json_string(out, field);
        out += ':';
        json_string(out, ch->node_name);
    }
    return out.empty() ? out : out + "}}";
}

std::string channel_def(const std::string& extras_json, std::string_view field) {
    // Only what channel_defs_json writes: {"x3d_def":{"field":"name",...}}.
    if (!extras_json.starts_with("{\"x3d_def\":{")) return {};
    const std::string key = "\"" + std::string(field) + "\":\"";
    std::size_t p = extras_json.find(key);
    if (p == std::string::npos) return {};
    std::string name;
    for (p += key.size(); p < extras_json.size() && extras_json[p] != '"'; ++p) {
        if (extras_json[p] != '\\' || p + 1 >= extras_json.size()) {
            name += extras_json[p];
        } else if (extras_json[++p] == 'u' && p + 4 < extras_json.size()) {
            name += static_cast<char>(std::stoi(extras_json.substr(p + 3, 2), nullptr, 16));
            p += 4;
        } else {
            name += extras_json[p];
        }
    }
    return name;
}

std::string unrefined_message(const std::string& container, const UnrefinedGeometry& u) {
    const bool proto = container.starts_with("PROTO ") || container == "ProtoDeclare";
    const bool hanim = container.starts_with("HAnim");
    if (container.ends_with(".skin"))
        return std::to_string(u.geometry) +
               (u.geometry == 1 ? " geometry node in the skin of "
                                : " geometry nodes in the skin of ") +
               std::to_string(u.containers) + "x " + container.substr(0, container.size() - 5) +
               (u.geometry == 1 ? " is" : " are") +
               " kept as written, not refined (skinCoordIndex/skinCoordWeight bind its "
               "vertices to joints; new vertices would have no binding)";
    std::string m =
        std::to_string(u.geometry) + (u.geometry == 1 ? " geometry node" : " geometry nodes") +
        " (IndexedFaceSet or triangle sets) inside " + std::to_string(u.containers) + "x " +
        container + (u.geometry == 1 ? " is" : " are") + " kept as written, not refined";
    if (proto)
        m += " (PROTO bodies and instances are not expanded: in classic text only face sets "
             "with no IS, DEF or USE inside are refined, in place; X3D XML ProtoDeclare and "
             "ProtoInstance are kept whole)";
    else if (hanim)
        m += " (H-Anim nodes are kept whole; their skin binding would not follow new vertices)";
    else
        m += " (" + container + " is not interpreted)";
    return m;
}

Status convert_triangle_set(const std::string& type, IfsInput& in,
                            const std::vector<std::int32_t>& index,
                            const std::vector<std::int32_t>& counts, const SourceLocation& at,
                            std::vector<std::size_t>& index_map, const ReadContext& ctx) {
    std::vector<std::int32_t>& out = in.coord_index;
    out.clear();
    const std::size_t n_points = in.points.size();
    auto tri = [&](std::size_t a, std::size_t b, std::size_t c,
                   const std::vector<std::int32_t>* src) {
        for (const std::size_t k : {a, b, c}) {
            out.push_back(src ? (*src)[k] : static_cast<std::int32_t>(k));
            index_map.push_back(k);
        }
        out.push_back(-1);
        index_map.push_back(c);
    };
    // A quad stays one face (a polygon of four corners), so per-face values keep their place.
    auto quad = [&](std::size_t a, const std::vector<std::int32_t>* src) {
        for (std::size_t k = a; k < a + 4; ++k) {
            out.push_back(src ? (*src)[k] : static_cast<std::int32_t>(k));
            index_map.push_back(k);
        }
        out.push_back(-1);
        index_map.push_back(a + 3);
    };
    if (type == "IndexedQuadSet" || type == "QuadSet") {
        const bool indexed = type == "IndexedQuadSet";
        const std::size_t n = indexed ? index.size() : n_points;
        for (std::size_t k = 0; k + 3 < n; k += 4) quad(k, indexed ? &index : nullptr);
        if (n % 4)
            ctx.report(Diagnostic::Kind::Repair,
                       type + (indexed ? " index has " : " has ") + std::to_string(n % 4) +
                           (indexed ? " trailing value" : " trailing point") +
                           (n % 4 == 1 ? "" : "s") + "; ignored",
                       at);
    } else if (type == "IndexedTriangleSet") {
        for (std::size_t k = 0; k + 2 < index.size(); k += 3) tri(k, k + 1, k + 2, &index);
        if (index.size() % 3)
            ctx.report(Diagnostic::Kind::Repair,
                       "IndexedTriangleSet index has " + std::to_string(index.size() % 3) +
                           (index.size() % 3 == 1 ? " trailing value" : " trailing values") +
                           "; ignored",
                       at);
    } else if (type == "TriangleSet") {
        for (std::size_t k = 0; k + 2 < n_points; k += 3) tri(k, k + 1, k + 2, nullptr);
    } else if (type == "IndexedTriangleFanSet" || type == "IndexedTriangleStripSet") {
        const bool fan = type == "IndexedTriangleFanSet";
        std::size_t begin = 0;
        for (std::size_t k = 0; k <= index.size(); ++k) {
            if (k < index.size() && index[k] != -1) continue;
            for (std::size_t j = begin; j + 2 < k; ++j) {
                if (fan)
                    tri(begin, j + 1, j + 2, &index);
                else if ((j - begin) % 2 == 0)
                    tri(j, j + 1, j + 2, &index);
                else
                    tri(j + 1, j, j + 2, &index);
            }
            begin = k + 1;
        }
    } else {  // TriangleFanSet / TriangleStripSet with counts
        const bool fan = type == "TriangleFanSet";
        std::size_t begin = 0;
        for (const std::int32_t c : counts) {
            if (c < 3 || begin + static_cast<std::size_t>(c) > n_points)
                return make_error(ErrorCode::Parse,
                                  type + (fan ? " fanCount " : " stripCount ") + std::to_string(c) +
                                      " is below 3 or past the " + std::to_string(n_points) +
                                      " points",
                                  at);
            const std::size_t end = begin + static_cast<std::size_t>(c);
            for (std::size_t j = begin; j + 2 < end; ++j) {
                if (fan)
                    tri(begin, j + 1, j + 2, nullptr);
                else if ((j - begin) % 2 == 0)
                    tri(j, j + 1, j + 2, nullptr);
                else
                    tri(j + 1, j, j + 2, nullptr);
            }
            begin = end;
        }
    }
    // Per-vertex attributes of these nodes follow the coordinates (no own index).
    return Ok{};
}

}  // namespace meshpost::detail
