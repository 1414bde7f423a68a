// simplify(): OpenMesh's quadric decimater behind meshpost's API (simplify.h).
// Named *openmesh* so that it gets OpenMesh's warning suppressions (src/CMakeLists.txt).
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModAspectRatioT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <algorithm>
#include <chrono>
#include <tuple>

#include "meshpost/experiment/openmesh_bridge.h"
#include "meshpost/experiment/simplify.h"

namespace meshpost {
namespace {

/// Positions and faces with bit-identical positions merged (if `weld`) and
/// unreferenced vertices dropped; faces that collapse to a repeated index are
/// dropped.
Mesh compacted(const Mesh& in, bool weld, std::size_t& merged) {
    const std::size_t n = in.vertex_count();
    std::vector<bool> used(n, false);
    for (const std::uint32_t i : in.indices) used[i] = true;
    std::vector<std::uint32_t> order;
    for (std::uint32_t v = 0; v < n; ++v)
        if (used[v]) order.push_back(v);
    const std::size_t referenced = order.size();
    auto key = [&](std::uint32_t v) {
        const Vec3f& p = in.positions[v];
        return std::tuple(p.x, p.y, p.z);
    };
    if (weld)
        std::stable_sort(order.begin(), order.end(),
                         [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
    std::vector<std::uint32_t> remap(n, kInvalidIndex);
    Mesh out;
    for (std::size_t i = 0; i < referenced; ++i) {
        if (i == 0 || !weld || key(order[i]) != key(order[i - 1]))
            out.positions.push_back(in.positions[order[i]]);
        remap[order[i]] = static_cast<std::uint32_t>(out.positions.size() - 1);
    }
    merged = referenced - out.positions.size();
    for (std::size_t f = 0; f < in.face_count(); ++f) {
        const auto [a, b, c] = in.face(f);
        const std::uint32_t x = remap[a], y = remap[b], z = remap[c];
        if (x != y && y != z && z != x) out.indices.insert(out.indices.end(), {x, y, z});
    }
    return out;
}

}  // namespace

Result<Simplified> simplify(const Mesh& mesh, const SimplifyOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    MESHPOST_TRY(validate(mesh));
    Simplified s;
    const Mesh input = compacted(mesh, options.weld, s.welded_vertices);
    OpenMeshTriMesh om = to_openmesh(input, &s.refused_faces);
    if (om.n_faces() == 0)
        return make_error(ErrorCode::InvalidMesh,
                          "simplify: OpenMesh refused every face of the mesh");
    // ModNormalFlippingT needs face normals; without them OpenMesh computes them
    // itself and says so on stderr (the library never prints).
    om.request_face_normals();
    om.update_face_normals();
    using Decimater = OpenMesh::Decimater::DecimaterT<OpenMeshTriMesh>;
    using Quadric = OpenMesh::Decimater::ModQuadricT<OpenMeshTriMesh>;
    Decimater decimater(om);
    Quadric::Handle quadric;
    decimater.add(quadric);
    decimater.module(quadric).unset_max_err();
    // Binary modules: forbid collapses that tilt a face too far (or flip it), and
    // ones that leave slivers thinner than the aspect limit.
    OpenMesh::Decimater::ModNormalFlippingT<OpenMeshTriMesh>::Handle flipping;
    if (options.max_normal_deviation_deg > 0) {
        decimater.add(flipping);
        decimater.module(flipping).set_max_normal_deviation(options.max_normal_deviation_deg);
    }
    OpenMesh::Decimater::ModAspectRatioT<OpenMeshTriMesh>::Handle aspect;
    if (options.min_aspect_ratio > 0) {
        decimater.add(aspect);
        decimater.module(aspect).set_aspect_ratio(static_cast<float>(options.min_aspect_ratio));
    }
    if (!decimater.initialize())
        return make_error(ErrorCode::Internal, "simplify: OpenMesh's decimater did not initialise");
    if (om.n_faces() > options.target_faces) decimater.decimate_to_faces(0, options.target_faces);
    om.garbage_collection();
    s.mesh = from_openmesh(om);
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return s;
}

}  // namespace meshpost
