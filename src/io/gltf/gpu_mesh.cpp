// SPDX-License-Identifier: Apache-2.0
// A mesh made ready for a GPU before glTF encoding (gpu_mesh.h): normals where there
// are none (recompute_normals, per corner, split at the refiner's feature angle), and
// meshoptimizer's vertex cache order of the triangles (Forsyth-style, as gltfpack) then
// its vertex fetch order of the vertices.
#include "io/gltf/gpu_mesh.h"

#include <meshoptimizer.h>

#include <array>
#include <cstdint>
#include <vector>

namespace meshpost::detail {
namespace {

bool has_normals(const Mesh& mesh) { return mesh.find(AttributeKind::Normal) != nullptr; }

// new face j was old face perm[j]: meshopt_optimizeVertexCache keeps each triangle's
// corners in order, so a triangle's three indices identify it among the faces of its
// first vertex (equal triangles are matched in their input order).
std::vector<std::uint32_t> face_permutation(const std::vector<std::uint32_t>& before,
                                            const std::vector<std::uint32_t>& after,
                                            std::size_t vertices) {
    const std::size_t faces = before.size() / 3;
    std::vector<std::uint32_t> start(vertices + 1, 0), ring(faces);
    for (std::size_t f = 0; f < faces; ++f) ++start[before[3 * f] + 1];
    for (std::size_t v = 0; v < vertices; ++v) start[v + 1] += start[v];
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < faces; ++f)
        ring[fill[before[3 * f]]++] = static_cast<std::uint32_t>(f);
    std::vector<std::uint32_t> perm(faces);
    for (std::size_t j = 0; j < faces; ++j) {
        const std::uint32_t a = after[3 * j], b = after[3 * j + 1], c = after[3 * j + 2];
        for (std::uint32_t k = start[a]; k < start[a + 1]; ++k) {
            const std::uint32_t f = ring[k];
            if (f == UINT32_MAX || before[3 * f + 1] != b || before[3 * f + 2] != c) continue;
            perm[j] = f;
            ring[k] = UINT32_MAX;  // used
            break;
        }
    }
    return perm;
}

void reorder(Mesh& m) {
    const std::size_t nv = m.positions.size();
    const std::size_t faces = m.face_count();
    std::vector<std::uint32_t> cached(m.indices.size());
    meshopt_optimizeVertexCache(cached.data(), m.indices.data(), m.indices.size(), nv);
    const std::vector<std::uint32_t> perm = face_permutation(m.indices, cached, nv);

    std::vector<unsigned int> remap(nv);
    std::size_t used =
        meshopt_optimizeVertexFetchRemap(remap.data(), cached.data(), cached.size(), nv);
    for (unsigned int& r : remap)  // unreferenced vertices keep their order, at the end
        if (r == ~0u) r = static_cast<unsigned int>(used++);

    std::vector<Vec3f> positions(nv);
    for (std::size_t v = 0; v < nv; ++v) positions[remap[v]] = m.positions[v];
    m.positions = std::move(positions);
    for (std::uint32_t& i : cached) i = remap[i];
    m.indices = std::move(cached);
    for (AttributeChannel& ch : m.attributes) {
        if (ch.binding == Binding::PerVertex) {
            if (ch.value_count() != nv) continue;  // validate() guarantees it
            std::vector<float> values(ch.values.size());
            for (std::size_t v = 0; v < nv; ++v)
                for (std::size_t c = 0; c < ch.components; ++c)
                    values[remap[v] * ch.components + c] = ch.values[v * ch.components + c];
            ch.values = std::move(values);
        } else if (ch.binding == Binding::PerFace) {
            std::vector<std::uint32_t> idx(faces);
            for (std::size_t j = 0; j < faces; ++j) idx[j] = ch.indices[perm[j]];
            ch.indices = std::move(idx);
        } else {
            std::vector<std::uint32_t> idx(3 * faces);
            for (std::size_t j = 0; j < faces; ++j)
                for (std::size_t k = 0; k < 3; ++k) idx[3 * j + k] = ch.indices[3 * perm[j] + k];
            ch.indices = std::move(idx);
        }
    }
}

}  // namespace

bool needs_gpu_preparation(const Mesh& mesh, const GpuMeshOptions& options) {
    if (mesh.face_count() == 0) return false;
    return options.optimize_order || (options.add_normals && !has_normals(mesh));
}

Mesh prepare_for_gpu(const Mesh& mesh, const GpuMeshOptions& options, GpuMeshStats& stats) {
    Mesh m = mesh;
    if (m.face_count() == 0) return m;
    if (options.add_normals && !has_normals(m)) {
        AttributeChannel n;
        n.name = "NORMAL";
        n.kind = AttributeKind::Normal;
        n.binding = Binding::PerCorner;
        n.components = 3;
        m.attributes.push_back(std::move(n));
        recompute_normals(m, options.normal_crease_angle);
        stats.normals_added = true;
    }
    if (options.optimize_order) {
        reorder(m);
        stats.reordered = true;
    }
    return m;
}

}  // namespace meshpost::detail
