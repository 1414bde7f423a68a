// SPDX-License-Identifier: Apache-2.0
// The refinement driver (SPEC §1): refine() checks its options and runs the levels;
// each level runs the stages of level.h in order over one LevelWorkspace:
// connectivity (connectivity.cpp, SPEC §1) -> flatness marks (flatness.cpp, SPEC §3)
// -> neighbour dilation (dilation.cpp, paper §4.1) -> size check (split.cpp) -> edge
// points (edge_points.cpp, stencil.cpp: SPEC §2, §4) -> 1→2/1→3/1→4 patterns
// (split.cpp, paper Fig. 2) -> attributes on their own connectivity (attributes.cpp,
// SPEC §5) -> tables given back -> faces (faces.cpp). After the levels: normals and
// tangents (tangents.cpp, SPEC §5).
#include "meshpost/refine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "refine/attributes.h"
#include "refine/connectivity.h"
#include "refine/dilation.h"
#include "refine/edge_points.h"
#include "refine/faces.h"
#include "refine/flatness.h"
#include "refine/level.h"
#include "refine/split.h"
#include "refine/tangents.h"

namespace meshpost {
namespace {

using detail::Connectivity;

// What the input holds that the refiner treats specially (reported once).
void report_input(const Connectivity& c, std::span<const std::uint32_t> indices,
                  Diagnostics& diagnostics) {
    auto note = [&](Diagnostic::Kind kind, std::string text) {
        diagnostics.push_back({kind, std::move(text), {}});
    };
    // Vertices where the refiner cuts a crease have several fans by design: they
    // are not the input's non-manifold vertices (the bundled knot has none, and
    // 234 were reported).
    std::size_t nonmanifold = c.nonmanifold_vertices;
    if (nonmanifold != 0) {
        std::vector<std::uint8_t> on_crease(c.vertex_count, 0);
        for (std::size_t h = 0; h < indices.size(); ++h)
            if (c.edge_flags[c.edge_of[h]] & detail::kEdgeCrease) {
                const std::size_t next = h % 3 == 2 ? h - 2 : h + 1;
                on_crease[indices[h]] = on_crease[indices[next]] = 1;
            }
        nonmanifold = 0;
        for (std::uint32_t v = 0; v < c.vertex_count; ++v)
            nonmanifold += c.vertex_kind[v] == detail::VertexKind::NonManifold && !on_crease[v];
    }
    if (c.nonmanifold_edges)
        note(Diagnostic::Kind::Repair,
             std::to_string(c.nonmanifold_edges) +
                 " non-manifold or inconsistently oriented edges are refined as "
                 "boundaries (the mesh is cut there)");
    if (nonmanifold)
        note(Diagnostic::Kind::Note,
             std::to_string(nonmanifold) +
                 (nonmanifold == 1 ? " non-manifold vertex uses" : " non-manifold vertices use") +
                 " the boundary or fallback rules");
    std::size_t isolated = 0;
    for (auto k : c.vertex_kind) isolated += k == detail::VertexKind::Isolated;
    if (isolated)
        note(Diagnostic::Kind::Note,
             std::to_string(isolated) + " isolated vertices are kept unchanged");
    if (c.degenerate_faces)
        note(Diagnostic::Kind::Note,
             std::to_string(c.degenerate_faces) +
                 " faces with a repeated vertex are refined as cut (they stay degenerate)");
}

struct LevelResult {
    Mesh mesh;
    LevelStats stats;
    /// When this level split every edge of a clean mesh and another level follows.
    std::optional<detail::PackedParent> parent;
};

// `owned` is the caller's intermediate mesh when `in` is one (levels 2+), whose
// positions and channels the level gives back before its faces. `parent` is what the
// level before kept when `in` is the split of every edge of its input.
Result<LevelResult> refine_level(const Mesh& in, Mesh* owned,
                                 std::optional<detail::PackedParent> parent,
                                 const RefineOptions& options, int level,
                                 Diagnostics& diagnostics) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    LevelStats st;
    st.level = level;
    st.vertices_in = in.vertex_count();
    st.faces_in = in.face_count();
    const bool features = options.rules == RefineRules::Features && !options.uniform;
    const unsigned threads =
        options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
    detail::LevelWorkspace ws;

    // Connectivity: derived, before this level allocates anything large, and the
    // parent's copy given back first (levels 2+ of a uniform refinement of a clean
    // mesh); else built, with the crease cuts.
    std::optional<Connectivity> derived;
    if (parent) derived = detail::derive_uniform_connectivity(*parent, in);
    parent.reset();
    st.connectivity_derived = derived.has_value();
    if (!options.uniform || options.tension.enabled || options.keep_creases)
        ws.face_normals = detail::unit_face_normals(in);
    if (derived) {
        ws.conn = std::move(*derived);
        derived.reset();
    } else {
        ws.conn = detail::build_with_creases(in, detail::crease_test(in, options, ws.face_normals),
                                             threads);
    }
    const Connectivity& c = ws.conn;
    st.edges = c.edge_count;
    st.boundary_edges = c.boundary_edges;
    st.nonmanifold_edges = c.nonmanifold_edges;
    for (std::uint32_t e = 0; e < c.edge_count; ++e)
        st.crease_edges += (c.edge_flags[e] & detail::kEdgeCrease) != 0;
    if (level == 1) report_input(c, in.indices, diagnostics);

    // Marks and dilation.
    ws.marked.assign(c.edge_count, 1);
    if (options.uniform) {
        st.threshold = 2.0;
        st.edges_marked = c.edge_count;
    } else {
        const std::size_t ti = std::min<std::size_t>(level - 1, options.thresholds.size() - 1);
        st.threshold = options.thresholds[ti];
        detail::mark_rough_edges(in, c, ws.face_normals, st.threshold, features, ws.marked);
        for (const std::uint8_t m : ws.marked) st.edges_marked += m;
        if (options.dilate && st.threshold <= 1.0)
            st.edges_dilated = detail::dilate_marks(in, c, ws.marked);
    }

    // Predicted size, checked before allocating the level; then the level's points.
    MESHPOST_ASSIGN_OR_RETURN(const detail::SplitSize size,
                              detail::plan_split(in, c, ws.marked, options, level));
    Mesh out;
    ws.eval.emplace(in, c, options, ws.face_normals, features);
    MESHPOST_TRY(detail::compute_edge_points(in, size, options, level, threads, ws, out.positions,
                                             st, diagnostics));
    detail::face_patterns(in, size, out.positions, ws, st);
    detail::refine_channels(in, ws, size, options, out);

    // When every edge splits and another level follows, that level derives its
    // connectivity from a copy of what it needs of this one's, if its tables are
    // large enough to be whole huge-page blocks, which go back to the kernel when
    // freed. Smaller ones come from the heap, where freed blocks may stay resident
    // (glibc's moving mmap threshold): derived 2-level bunny peaked at 40 MiB, not 33.
    const std::size_t nf = in.face_count();
    std::optional<detail::PackedParent> next;
    if (size.all_marked && level < options.levels && !options.keep_creases && !features &&
        std::size_t(12) * nf * sizeof(std::uint32_t) >= detail::kHugePageAdviceBytes)
        next = detail::PackedParent::pack(in.indices, c);
    // Release point: the faces need edge_of, the edge vertices and the patterns only.
    // Nor (when it is this function's to give) the input's positions and channels:
    // out begins with a copy of them.
    ws.release_for_faces(size.all_marked);
    if (owned) {
        std::vector<Vec3f>().swap(owned->positions);
        std::vector<AttributeChannel>().swap(owned->attributes);
    }
    detail::write_faces(in, ws, size, threads, out.indices);

    st.vertices_out = out.vertex_count();
    st.faces_out = out.face_count();
    st.seconds = std::chrono::duration<double>(clock::now() - t0).count();
    return LevelResult{std::move(out), st, std::move(next)};
}

// refine() after its checks, with position_error resolved.
Result<Refined> refine_levels(const Mesh& mesh, const RefineOptions& options) {
    Refined r;
    const Mesh* current = &mesh;  // level 1 reads the caller's mesh without a copy
    std::optional<detail::PackedParent> parent;
    for (int level = 1; level <= options.levels && current->face_count() > 0; ++level) {
        MESHPOST_ASSIGN_OR_RETURN(
            LevelResult lr,
            refine_level(*current, current == &r.mesh ? &r.mesh : nullptr,
                         std::exchange(parent, std::nullopt), options, level, r.stats.diagnostics));
        r.mesh = std::move(lr.mesh);
        parent = std::move(lr.parent);
        current = &r.mesh;
        r.stats.levels.push_back(lr.stats);
        if (options.on_level) options.on_level(level);
    }
    if (current == &mesh) r.mesh = mesh;
    if (options.recompute_normals && options.levels > 0) {
        const bool features = options.rules == RefineRules::Features && !options.uniform;
        // Feature rules: a per-corner normal channel keeps the input's smoothing groups
        // (the corners that share a normal value, carried through the levels on the
        // channel's own connectivity): each value becomes the area-weighted normal of
        // the refined faces at its corners, so split normals stay split.
        std::vector<std::pair<std::size_t, AttributeChannel>> grouped;
        if (features)
            for (std::size_t i = 0; i < r.mesh.attributes.size(); ++i) {
                const AttributeChannel& a = r.mesh.attributes[i];
                if (a.kind == AttributeKind::Normal && a.binding == Binding::PerCorner)
                    grouped.emplace_back(i, detail::grouped_normals(r.mesh, a));
            }
        recompute_normals(r.mesh, options.crease_angle);
        for (auto& [i, a] : grouped) r.mesh.attributes[i] = std::move(a);
    }
    // Tangents follow the refined geometry and the recomputed normals; a mesh that
    // is neither refined nor renormalled keeps its own.
    const bool changed = r.mesh.vertex_count() > mesh.vertex_count() ||
                         (options.recompute_normals && options.levels > 0);
    if (options.regenerate_tangents && changed && r.mesh.find(AttributeKind::Tangent) &&
        !detail::regenerate_tangents(r.mesh))
        r.stats.diagnostics.push_back(
            {Diagnostic::Kind::Note,
             "tangents are interpolated, not regenerated: the mesh has no texture coordinates",
             {}});
    return r;
}

}  // namespace

Result<Refined> refine(const Mesh& mesh, const RefineOptions& options) {
    if (options.levels < 0 || options.levels > 8)
        return make_error(ErrorCode::Usage,
                          "levels must be between 0 and 8, not " + std::to_string(options.levels));
    if (!options.uniform && options.thresholds.empty())
        return make_error(ErrorCode::Usage, "adaptive refinement needs at least one threshold");
    if (options.tension.enabled && !(options.tension.alpha > 0))
        return make_error(ErrorCode::Usage, "tension alpha must be positive");
    if (!(options.feature_angle >= 0) || !(options.offset_slack >= 0) ||
        !std::isfinite(options.offset_slack))
        return make_error(ErrorCode::Usage,
                          "the feature angle and the offset slack must be finite and >= 0");
    if (!std::isfinite(options.position_error) || !std::isfinite(options.error_slack))
        return make_error(ErrorCode::Usage, "the position error and its slack must be finite");
    MESHPOST_TRY(validate(mesh));
    if (!std::isfinite(options.source_error) || !std::isfinite(options.source_slack) ||
        !std::isfinite(options.source_min_steps) || !(options.decimated_feature_angle >= 0))
        return make_error(ErrorCode::Usage,
                          "the source error, its slack and its step threshold must be finite");
    // The decoded mesh's own error, when the caller does not give it: its
    // quantization step (levels 2+ refine a mesh that no longer carries it).
    RefineOptions resolved;
    const RefineOptions* opts = &options;
    auto edit = [&]() -> RefineOptions& {
        if (opts != &resolved) {
            resolved = options;
            opts = &resolved;
        }
        return resolved;
    };
    if (options.position_error == 0 && mesh.quantization.is_set() &&
        std::isfinite(mesh.quantization.step))
        edit().position_error = mesh.quantization.step;
    // The decimated schedule (docs/algorithm.md §3c), where the input says how far it
    // is from its original and that is more than its quantization explains.
    const double source = options.source_error == 0 ? mesh.source_error : options.source_error;
    const bool features = options.rules == RefineRules::Features && !options.uniform;
    // Without a known step, that of a 14-bit grid over the bounding box (meshpost's
    // default --qp): a source error far below it says the mesh is its original.
    double step = opts->position_error > 0 ? opts->position_error : 0;
    if (step == 0 && source > 0) {
        const Bounds b = bounds(mesh.positions);
        const double dx = double(b.max.x) - b.min.x, dy = double(b.max.y) - b.min.y,
                     dz = double(b.max.z) - b.min.z;
        step = std::max({dx, dy, dz}) / 16383.0;
    }
    if (features && source > 0 && std::isfinite(source) &&
        source >= options.source_min_steps * step && options.source_slack >= 0) {
        RefineOptions& o = edit();
        o.source_error = source;
        if (o.thresholds_from_source) o.thresholds.insert(o.thresholds.begin(), 2.0);
        if (o.tension_from_source) o.tension.enabled = false;
        if (o.feature_angle_from_shape && o.decimated_feature_angle > o.feature_angle) {
            o.soft_feature_angle = o.feature_angle;
            o.feature_angle = o.decimated_feature_angle;
        }
    } else if (options.source_error != -1) {
        edit().source_error = -1;  // the stencils' offset cap ignores it
    }
    auto r = refine_levels(mesh, *opts);
    if (r && opts->source_error > 0)
        r->stats.diagnostics.push_back(
            {Diagnostic::Kind::Note,
             "decimated schedule (docs/algorithm.md 3c): the input is " +
                 std::to_string(opts->source_error) + " (RMS) from its original, " +
                 std::to_string(opts->source_error / step) +
                 " quantization steps; level 1 splits every edge, tension off",
             {}});
    return r;
}

}  // namespace meshpost
