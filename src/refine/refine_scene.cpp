// SPDX-License-Identifier: Apache-2.0
// Scene-level refinement: shapes are independent, so they run in parallel; each
// result lands in its own slot, so the output is the same for any thread count.
#include <algorithm>
#include <atomic>
#include <optional>
#include <thread>

#include "meshpost/refine.h"

namespace meshpost {

RefineOptions options_for_shape(const RefineOptions& options, const Shape& s) {
    RefineOptions o = options;
    if (s.crease_angle) {
        if (o.feature_angle_from_shape) o.feature_angle = *s.crease_angle;
        if (o.crease_angle_from_shape) o.crease_angle = *s.crease_angle;
        // Set now: the decimated schedule keeps it (refine(), docs/algorithm.md §3c).
        o.feature_angle_from_shape = false;
    }
    return o;
}

Result<SceneRefined> refine(const Scene& scene, const RefineOptions& options, unsigned threads) {
    SceneRefined out;
    out.scene = scene;
    const std::size_t n = scene.shapes.size();
    out.shapes.resize(n);
    std::vector<std::optional<Error>> errors(n);
    std::vector<Mesh> meshes(n);
    std::atomic<std::size_t> next{0};
    // Threads left over when there are fewer shapes than threads go inside each
    // shape's levels (a single large shape gets them all).
    const unsigned total =
        threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : threads;
    const unsigned outer =
        static_cast<unsigned>(std::min<std::size_t>(total, std::max<std::size_t>(n, 1)));
    const unsigned inner_threads = std::max(1u, total / outer);
    auto work = [&] {
        for (std::size_t i = next++; i < n; i = next++) {
            const Shape& s = scene.shapes[i];
            ShapeRefineReport& rep = out.shapes[i];
            rep.shape = i;
            rep.faces_in = s.mesh.face_count();
            rep.vertices_in = s.mesh.vertex_count();
            if (s.mode != PrimitiveMode::Triangles) {
                rep.faces_out = rep.faces_in;
                rep.vertices_out = rep.vertices_in;
                rep.stats.diagnostics.push_back(
                    {Diagnostic::Kind::Note,
                     "shape " + std::to_string(i) + (s.name.empty() ? "" : " \"" + s.name + "\"") +
                         " is not made of triangles; passed through unrefined",
                     {}});
                continue;
            }
            RefineOptions o = options_for_shape(options, s);
            if (o.threads == 1) o.threads = inner_threads;  // else the caller's own count
            auto r = refine(s.mesh, o);
            if (!r) {
                Error e = std::move(r).error();
                e.message = "shape " + std::to_string(i) +
                            (s.name.empty() ? "" : " \"" + s.name + "\"") + ": " + e.message;
                errors[i] = std::move(e);
                continue;
            }
            rep.refined = true;
            rep.stats = std::move(r->stats);
            meshes[i] = std::move(r->mesh);
            rep.faces_out = meshes[i].face_count();
            rep.vertices_out = meshes[i].vertex_count();
        }
    };
    const unsigned t = outer;
    if (t <= 1) {
        work();
    } else {
        std::vector<std::thread> pool;
        for (unsigned k = 0; k < t; ++k) pool.emplace_back(work);
        for (auto& th : pool) th.join();
    }
    for (std::size_t i = 0; i < n; ++i)
        if (errors[i]) return std::move(*errors[i]);
    for (std::size_t i = 0; i < n; ++i)
        if (out.shapes[i].refined) out.scene.shapes[i].mesh = std::move(meshes[i]);
    return out;
}

}  // namespace meshpost
