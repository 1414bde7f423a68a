// OFF via OpenMesh::IO (read into a PolyMesh, fan-triangulate; write from a PolyMesh).
#include "io/off_openmesh.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <sstream>
#include <string>
#include <vector>

namespace meshpost::detail {
namespace {

using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

}  // namespace

Result<Mesh> read_off_openmesh(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    try {
        PolyMesh pm;
        pm.request_vertex_normals();
        pm.request_vertex_colors();
        std::istringstream in(
            std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
            std::ios::in | std::ios::binary);
        OpenMesh::IO::Options opt =
            OpenMesh::IO::Options::VertexNormal | OpenMesh::IO::Options::VertexColor;
        if (!OpenMesh::IO::read_mesh(pm, in, ".off", opt))
            return make_error(ErrorCode::Parse, "OpenMesh could not read this OFF file", ctx.at());
        const std::uint64_t nv = pm.n_vertices();
        if (ctx.options != nullptr && nv > ctx.options->limits.max_vertices)
            return make_error(ErrorCode::LimitExceeded,
                              "OFF mesh has " + std::to_string(nv) +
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
        for (const auto fh : pm.faces()) {
            std::vector<std::uint32_t> poly;
            for (const auto vh : pm.fv_range(fh))
                poly.push_back(static_cast<std::uint32_t>(vh.idx()));
            if (poly.size() > 3) ++polygons;
            if (ctx.options != nullptr && poly.size() > ctx.options->limits.max_polygon_size)
                return make_error(ErrorCode::LimitExceeded,
                                  "OFF face " + std::to_string(fh.idx()) + " has " +
                                      std::to_string(poly.size()) +
                                      " vertices, over the limit of " +
                                      std::to_string(ctx.options->limits.max_polygon_size),
                                  ctx.at());
            for (std::size_t i = 1; i + 1 < poly.size(); ++i)
                out.indices.insert(out.indices.end(), {poly[0], poly[i], poly[i + 1]});
        }
        if (ctx.options != nullptr && out.face_count() > ctx.options->limits.max_faces)
            return make_error(ErrorCode::LimitExceeded,
                              "OFF mesh has " + std::to_string(out.face_count()) +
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
        return make_error(ErrorCode::Parse, std::string("OpenMesh OFF reader failed: ") + e.what(),
                          ctx.at());
    }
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
        if (!mesh.attributes.empty())
            diagnostics.push_back(Diagnostic{
                Diagnostic::Kind::Loss,
                "OFF output: attribute channels (" + std::to_string(mesh.attributes.size()) +
                    ") are not written; OFF carries positions only here",
                {}});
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
