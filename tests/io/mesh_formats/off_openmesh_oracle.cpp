// SPDX-License-Identifier: Apache-2.0
// The former OFF and ASCII STL paths through OpenMesh::IO (read into a PolyMesh,
// fan-triangulate; write from a PolyMesh), kept as the oracle of the readers and
// the OFF writer that replaced them (tests/io/mesh_formats/off_stl_test.cpp).
#include "off_openmesh_oracle.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace meshpost::detail {
namespace {

using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

}  // namespace

namespace {

// Polygons as the OFF pre-check read them: sizes, and the indices one after another.
struct Polygons {
    std::vector<std::uint32_t> sizes, indices;
};

// `faces`: the polygons to use instead of OpenMesh's (OFF). OpenMesh then reads only
// the vertex data: a PolyMesh cannot hold non-manifold faces, and OpenMesh's
// importer adds them on duplicated vertices (printing "complex vertex"), which
// would silently cut the mesh apart where the refiner should see and report it.
Result<Mesh> read_with_openmesh(std::span<const std::uint8_t> bytes, const char* ext,
                                const char* what, const ReadContext& ctx,
                                const Polygons* faces = nullptr) {
    try {
        PolyMesh pm;
        pm.request_vertex_normals();
        pm.request_vertex_colors();
        std::istringstream in(
            std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
            std::ios::in | std::ios::binary);
        OpenMesh::IO::Options opt =
            OpenMesh::IO::Options::VertexNormal | OpenMesh::IO::Options::VertexColor;
        if (!OpenMesh::IO::read_mesh(pm, in, ext, opt))
            return make_error(ErrorCode::Parse,
                              std::string("OpenMesh could not read this ") + what + " file",
                              ctx.at());
        const std::uint64_t nv = pm.n_vertices();
        if (faces != nullptr)
            for (const std::uint32_t i : faces->indices)
                if (i >= nv)
                    return make_error(ErrorCode::Parse,
                                      std::string("OpenMesh read ") + std::to_string(nv) +
                                          " vertices from this " + what +
                                          " file, fewer than its faces use",
                                      ctx.at());
        if (ctx.options != nullptr && nv > ctx.options->limits.max_vertices)
            return make_error(ErrorCode::LimitExceeded,
                              std::string(what) + " mesh has " + std::to_string(nv) +
                                  " vertices, over the limit of " +
                                  std::to_string(ctx.options->limits.max_vertices) +
                                  " (raise it with --max-vertices)",
                              ctx.at());
        Mesh out;
        out.positions.reserve(nv);
        for (const auto vh : pm.vertices()) {
            const auto& p = pm.point(vh);
            out.positions.push_back({p[0], p[1], p[2]});
        }
        std::size_t polygons = 0;
        if (faces != nullptr) {
            std::size_t at = 0;
            for (const std::uint32_t n : faces->sizes) {
                if (n > 3) ++polygons;
                const std::uint32_t* poly = faces->indices.data() + at;
                for (std::uint32_t i = 1; i + 1 < n; ++i)
                    out.indices.insert(out.indices.end(), {poly[0], poly[i], poly[i + 1]});
                at += n;
            }
        }
        for (const auto fh : pm.faces()) {
            std::vector<std::uint32_t> poly;
            for (const auto vh : pm.fv_range(fh))
                poly.push_back(static_cast<std::uint32_t>(vh.idx()));
            if (poly.size() > 3) ++polygons;
            if (ctx.options != nullptr && poly.size() > ctx.options->limits.max_polygon_size)
                return make_error(ErrorCode::LimitExceeded,
                                  std::string(what) + " face " + std::to_string(fh.idx()) +
                                      " has " + std::to_string(poly.size()) +
                                      " vertices, over the limit of " +
                                      std::to_string(ctx.options->limits.max_polygon_size),
                                  ctx.at());
            for (std::size_t i = 1; i + 1 < poly.size(); ++i)
                out.indices.insert(out.indices.end(), {poly[0], poly[i], poly[i + 1]});
        }
        if (ctx.options != nullptr && out.face_count() > ctx.options->limits.max_faces)
            return make_error(ErrorCode::LimitExceeded,
                              std::string(what) + " mesh has " + std::to_string(out.face_count()) +
                                  " triangles, over the limit of " +
                                  std::to_string(ctx.options->limits.max_faces) +
                                  " (raise it with --max-faces)",
                              ctx.at());
        if (polygons > 0)
            ctx.report(Diagnostic::Kind::Note, std::to_string(polygons) +
                                                   " OFF polygons with more than 3 vertices were "
                                                   "fan-triangulated");
        if (opt.check(OpenMesh::IO::Options::VertexNormal)) {
            AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, {}, {}};
            for (const auto vh : pm.vertices()) {
                const auto& v = pm.normal(vh);
                n.values.insert(n.values.end(), {v[0], v[1], v[2]});
            }
            out.attributes.push_back(std::move(n));
        }
        if (opt.check(OpenMesh::IO::Options::VertexColor)) {
            AttributeChannel c{"COLOR_0", AttributeKind::Color, Binding::PerVertex, 3, {}, {}};
            for (const auto vh : pm.vertices()) {
                const auto& v = pm.color(vh);
                for (int k = 0; k < 3; ++k) c.values.push_back(static_cast<float>(v[k]) / 255.0f);
            }
            out.attributes.push_back(std::move(c));
        }
        return out;
    } catch (const std::exception& e) {
        return make_error(ErrorCode::Parse,
                          std::string("OpenMesh ") + what + " reader failed: " + e.what(),
                          ctx.at());
    }
}

}  // namespace

// A line-level check of ASCII OFF structure before OpenMesh reads it. OpenMesh's
// OFF reader loops forever on some malformed face lists (found by the byte-flip
// test) and silently skips faces with an index past the vertex count; this pass
// turns both into errors with the line number. It reads only the counts and face
// index lists; OpenMesh does the actual reading -- of `canonical`, the same content
// with comments and blank lines gone and the counts on their own line: OpenMesh
// takes the first raw line as the header and reads the counts after it with >>,
// leaving them uninitialised at end of input (a fuzz finding: "OFF 0 0 0" with no
// newline made it reserve gigabytes), so it must see exactly what was checked.
// The canonical copy has the vertices only; the checked polygons go to `faces`.
static Status lint_ascii_off(std::span<const std::uint8_t> bytes, const ReadContext& ctx,
                             std::string& canonical, Polygons& faces) {
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    std::size_t pos = 0;
    std::uint32_t line_no = 0;
    auto next_line = [&](std::string_view& out) {
        while (pos < text.size()) {
            const std::size_t end = std::min(text.find('\n', pos), text.size());
            std::string_view l = text.substr(pos, end - pos);
            pos = end + 1;
            ++line_no;
            if (const auto hash = l.find('#'); hash != std::string_view::npos)
                l = l.substr(0, hash);
            while (!l.empty() && std::isspace(static_cast<unsigned char>(l.front())))
                l.remove_prefix(1);
            while (!l.empty() && std::isspace(static_cast<unsigned char>(l.back())))
                l.remove_suffix(1);
            if (!l.empty()) {
                out = l;
                return true;
            }
        }
        return false;
    };
    auto ints = [](std::string_view l, std::vector<std::int64_t>& out, std::size_t max) {
        out.clear();
        while (!l.empty() && out.size() < max) {
            while (!l.empty() && std::isspace(static_cast<unsigned char>(l.front())))
                l.remove_prefix(1);
            if (l.empty()) break;
            std::int64_t v = 0;
            const auto r = std::from_chars(l.data(), l.data() + l.size(), v);
            if (r.ec != std::errc() ||
                (r.ptr != l.data() + l.size() && !std::isspace(static_cast<unsigned char>(*r.ptr))))
                return false;
            out.push_back(v);
            l.remove_prefix(static_cast<std::size_t>(r.ptr - l.data()));
        }
        return true;
    };
    auto err = [&](const std::string& msg) {
        return make_error(ErrorCode::Parse, "OFF: " + msg, ctx.at(line_no));
    };
    std::string_view l;
    if (!next_line(l)) return err("empty file");
    const auto key_end = l.find_first_of(" \t");
    const std::string_view key = l.substr(0, key_end);
    if (key.find("OFF") == std::string_view::npos) return err("missing OFF header");
    // Binary OFF and the 4OFF/nOFF variants cannot be checked here, and OpenMesh
    // trusts their counts (the fuzzers made it allocate gigabytes): refused.
    if (l.find("BINARY") != std::string_view::npos)
        return make_error(ErrorCode::Unsupported, "binary OFF is not supported", ctx.at(line_no));
    const bool dim4 = key.find('4') != std::string_view::npos || key.starts_with("n");
    if (dim4)
        return make_error(ErrorCode::Unsupported, "4OFF/nOFF variants are not supported",
                          ctx.at(line_no));
    {
        // [ST][C][N][4][n]OFF, nothing else before or after.
        std::string_view k = key;
        if (k.starts_with("ST")) k.remove_prefix(2);
        if (k.starts_with("C")) k.remove_prefix(1);
        if (k.starts_with("N")) k.remove_prefix(1);
        if (k.starts_with("4")) k.remove_prefix(1);
        if (k.starts_with("n")) k.remove_prefix(1);
        if (k != "OFF")
            return err("'" + std::string(key.substr(0, 40)) + "' is not an OFF header keyword");
    }
    const bool plain = key == "OFF";
    const std::string_view counts =
        key_end == std::string_view::npos ? std::string_view() : l.substr(key_end);
    std::vector<std::int64_t> v;
    if (!ints(counts, v, 3) || v.empty()) {
        if (!next_line(l) || !ints(l, v, 3)) return err("bad vertex/face counts");
    }
    if (v.size() < 2 || v[0] < 0 || v[1] < 0) return err("bad vertex/face counts");
    const Limits lim = ctx.options ? ctx.options->limits : Limits{};
    const auto nv = static_cast<std::uint64_t>(v[0]), nf = static_cast<std::uint64_t>(v[1]);
    if (nv > lim.max_vertices)
        return make_error(ErrorCode::LimitExceeded,
                          "OFF declares " + std::to_string(nv) + " vertices, over the limit of " +
                              std::to_string(lim.max_vertices) + " (raise it with --max-vertices)",
                          ctx.at(line_no));
    if (nf > lim.max_faces)
        return make_error(ErrorCode::LimitExceeded,
                          "OFF declares " + std::to_string(nf) + " faces, over the limit of " +
                              std::to_string(lim.max_faces) + " (raise it with --max-faces)",
                          ctx.at(line_no));
    canonical.clear();
    canonical.reserve(bytes.size() + 32);
    canonical.append(key).append("\n");
    canonical.append(std::to_string(nv)).append(" 0 0\n");
    for (std::uint64_t i = 0; i < nv; ++i) {
        if (!next_line(l))
            return err("truncated: " + std::to_string(i) + " of " + std::to_string(nv) +
                       " vertices");
        if (plain) {
            // Exactly the three coordinates OpenMesh reads, so nothing shifts.
            std::string_view rest = l;
            for (int c = 0; c < 3; ++c) {
                while (!rest.empty() && std::isspace(static_cast<unsigned char>(rest.front())))
                    rest.remove_prefix(1);
                const std::size_t end = std::min(rest.find_first_of(" \t\r"), rest.size());
                float x = 0;
                const auto r = std::from_chars(rest.data(), rest.data() + end, x);
                if (end == 0 || r.ec != std::errc() || r.ptr != rest.data() + end)
                    return err("vertex " + std::to_string(i) + ": three coordinates expected");
                canonical.append(rest.substr(0, end)).append(c < 2 ? " " : "\n");
                rest.remove_prefix(end);
            }
        } else {
            canonical.append(l).append("\n");
        }
    }
    for (std::uint64_t f = 0; f < nf; ++f) {
        if (!next_line(l))
            return err("truncated: " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
        std::vector<std::int64_t> head;
        if (!ints(l, head, 1) || head.empty())
            return err("face " + std::to_string(f) + ": no vertex count");
        const std::int64_t n = head[0];
        if (n < 3 || static_cast<std::uint64_t>(n) > lim.max_polygon_size)
            return err("face " + std::to_string(f) + " has " + std::to_string(n) +
                       " vertices (3.." + std::to_string(lim.max_polygon_size) + " allowed)");
        std::vector<std::int64_t> all;
        // Only the count and its indices must be integers; colours may follow.
        const std::string_view rest = l;
        if (!ints(rest, all, static_cast<std::size_t>(n) + 1) ||
            all.size() < static_cast<std::size_t>(n) + 1)
            return err("face " + std::to_string(f) + " lists fewer than " + std::to_string(n) +
                       " vertex indices");
        for (std::size_t k = 1; k < all.size(); ++k)
            if (all[k] < 0 || static_cast<std::uint64_t>(all[k]) >= nv)
                return err("face " + std::to_string(f) + " index " + std::to_string(all[k]) +
                           " is past the " + std::to_string(nv) + " vertices");
        faces.sizes.push_back(static_cast<std::uint32_t>(n));
        for (std::size_t k = 1; k < all.size(); ++k)
            faces.indices.push_back(static_cast<std::uint32_t>(all[k]));
    }
    return Ok{};
}

Result<Mesh> read_off_openmesh(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    std::string canonical;
    Polygons faces;
    MESHPOST_TRY(lint_ascii_off(bytes, ctx, canonical, faces));
    return read_with_openmesh(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(canonical.data()),
                                      canonical.size()),
        ".off", "OFF", ctx, &faces);
}

Result<Mesh> read_ascii_stl_openmesh(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    MESHPOST_ASSIGN_OR_RETURN(Mesh mesh, read_with_openmesh(bytes, ".stl", "ASCII STL", ctx));
    mesh.attributes.clear();  // OpenMesh's STL reader has no vertex data beyond positions
    if (3 * mesh.face_count() > mesh.vertex_count())
        ctx.report(Diagnostic::Kind::Repair,
                   "welded the STL triangle soup (" + std::to_string(3 * mesh.face_count()) +
                       " corners) into " + std::to_string(mesh.vertex_count()) +
                       " vertices by identical position");
    return mesh;
}

Result<std::vector<std::uint8_t>> write_off_openmesh(const Mesh& mesh, Diagnostics& diagnostics) {
    MESHPOST_TRY(validate(mesh));
    try {
        PolyMesh pm;
        std::vector<PolyMesh::VertexHandle> vh;
        vh.reserve(mesh.positions.size());
        for (const Vec3f& p : mesh.positions)
            vh.push_back(pm.add_vertex(PolyMesh::Point(p.x, p.y, p.z)));
        // OpenMesh refuses faces that would make an edge or vertex non-manifold (and
        // prints to its log); those faces get copies of their vertices.
        std::size_t split = 0;
        for (std::size_t f = 0; f < mesh.face_count(); ++f) {
            const auto t = mesh.face(f);
            const bool degenerate = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
            PolyMesh::FaceHandle fh;
            if (!degenerate) fh = pm.add_face(vh[t[0]], vh[t[1]], vh[t[2]]);
            if (!fh.is_valid()) {
                std::vector<PolyMesh::VertexHandle> copy;
                for (const std::uint32_t i : t) {
                    const Vec3f& p = mesh.positions[i];
                    copy.push_back(pm.add_vertex(PolyMesh::Point(p.x, p.y, p.z)));
                }
                pm.add_face(copy);
                ++split;
            }
        }
        if (split > 0)
            diagnostics.push_back(
                Diagnostic{Diagnostic::Kind::Repair,
                           "OFF output: " + std::to_string(split) +
                               " faces that OpenMesh cannot attach (non-manifold or repeated "
                               "vertex) are written with their own copies of the vertices",
                           {}});
        if (!mesh.attributes.empty()) {
            std::string names;
            for (const AttributeChannel& ch : mesh.attributes)
                names += (names.empty() ? "" : ", ") + ch.name;
            diagnostics.push_back(
                Diagnostic{Diagnostic::Kind::Loss,
                           "OFF output: attribute channels (" + names +
                               ") are not written; OFF carries positions only here",
                           {}});
        }
        std::ostringstream os(std::ios::out | std::ios::binary);
        if (!OpenMesh::IO::write_mesh(pm, os, ".off", OpenMesh::IO::Options::Default, 9))
            return make_error(ErrorCode::Io, "OpenMesh could not write OFF");
        const std::string s = std::move(os).str();
        return std::vector<std::uint8_t>(s.begin(), s.end());
    } catch (const std::exception& e) {
        return make_error(ErrorCode::Internal,
                          std::string("OpenMesh OFF writer failed: ") + e.what());
    }
}

}  // namespace meshpost::detail
