// SPDX-License-Identifier: Apache-2.0
// Undoing position quantization: low-pass filtering inside the cells.
//
// This work is based on:
//   G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 1995
//   (lambda|mu smoothing: a shrinking Laplacian step, then an inflating one, so
//   that curvature on scales above a few edges is kept).
// Each step is projected back into the vertices' quantization cells, so the worst
// case is bounded by the quantization itself. Creases are kept as in feature-
// preserving subdivision: a vertex on one crease line (two crease edges) is smoothed
// along it only, a corner not at all. Laplacian smoothing alone would pull every
// vertex of a sphere onto the inner wall of its cell; a vertex update that fits
// faces to filtered normals (Sun et al. 2007, tried first) also flattens curved
// parts and gave half the gain on the bunny.
#include "meshpost/restore.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "core/math.h"
#include "refine/connectivity.h"

namespace meshpost {
namespace {

using detail::Vec3d;

constexpr std::uint32_t kNone = ~std::uint32_t{0};

// For each half-edge 3f+k (from corner k to k+1), the half-edge of the one other
// face on that edge, or kNone (boundary, non-manifold or degenerate): the refiner's
// edges (refine/connectivity.h: one id per unordered vertex pair) that hold exactly
// two half-edges, in either orientation. Unlike Connectivity::twin, two faces of
// opposite orientation are paired: smoothing needs only the shared edge.
std::vector<std::uint32_t> pair_half_edges(const Mesh& mesh) {
    const detail::Connectivity c = detail::build_connectivity(mesh);
    const std::uint32_t h = static_cast<std::uint32_t>(mesh.indices.size());
    std::vector<std::uint8_t> count(c.edge_count, 0);       // half-edges, up to 3
    std::vector<std::uint32_t> other(c.edge_count, kNone);  // one not edge_half
    auto degenerate = [&](std::uint32_t e) {
        return mesh.indices[e] == mesh.indices[detail::next_corner(e)];
    };
    for (std::uint32_t e = 0; e < h; ++e) {
        if (degenerate(e)) continue;
        const std::uint32_t edge = c.edge_of[e];
        if (count[edge] < 3) ++count[edge];
        if (e != c.edge_half[edge]) other[edge] = e;
    }
    std::vector<std::uint32_t> twin(h, kNone);
    for (std::uint32_t e = 0; e < h; ++e) {
        if (degenerate(e)) continue;
        const std::uint32_t edge = c.edge_of[e];
        if (count[edge] == 2) twin[e] = e == c.edge_half[edge] ? other[edge] : c.edge_half[edge];
    }
    return twin;
}

struct Cells {
    std::vector<double> lo, hi;  // 3 per vertex
};

Cells make_cells(const Mesh& mesh, const Quantization& q) {
    Cells c;
    const std::size_t n = mesh.vertex_count();
    c.lo.resize(3 * n);
    c.hi.resize(3 * n);
    // A hair inside the cell walls, so that rounding to float cannot cross them;
    // the exact check after the float conversion has the last word anyway.
    const double half = 0.5 * q.step * (1.0 - 1e-6);
    for (std::size_t v = 0; v < n; ++v) {
        const Vec3f& p = mesh.positions[v];
        const double d[3] = {p.x, p.y, p.z};
        for (int a = 0; a < 3; ++a) {
            double lo = d[a] - half, hi = d[a] + half;
            if (q.has_grid) {
                const double centre =
                    q.origin[a] + static_cast<double>(quantized_coordinate(q, a, d[a])) * q.step;
                lo = std::max(centre - half, q.origin[a]);
                hi = std::min(centre + half, q.origin[a] + q.range);
                if (lo > d[a]) lo = d[a];
                if (hi < d[a]) hi = d[a];
            }
            c.lo[3 * v + a] = lo;
            c.hi[3 * v + a] = hi;
        }
    }
    return c;
}

}  // namespace

std::int64_t quantized_coordinate(const Quantization& q, int axis, double x) noexcept {
    return static_cast<std::int64_t>(std::floor((x - q.origin[axis]) / q.step + 0.5));
}

Quantization grid_from_bounds(const Mesh& mesh, int bits) noexcept {
    Quantization q;
    if (bits < 1 || bits > 30 || mesh.positions.empty()) return q;
    const Bounds b = bounds(mesh.positions);
    q.origin[0] = b.min.x;
    q.origin[1] = b.min.y;
    q.origin[2] = b.min.z;
    q.range =
        std::max({double(b.max.x) - b.min.x, double(b.max.y) - b.min.y, double(b.max.z) - b.min.z});
    if (!(q.range > 0)) return Quantization{};
    q.bits = static_cast<std::uint8_t>(bits);
    q.step = q.range / static_cast<double>((std::uint64_t{1} << bits) - 1);
    q.has_grid = true;
    return q;
}

Restored restore(const Mesh& mesh, const RestoreOptions& options) {
    const auto t0 = std::chrono::steady_clock::now();
    Restored out{mesh, {}};
    RestoreStats& st = out.stats;
    const Quantization& q = mesh.quantization;
    const std::size_t n = mesh.vertex_count(), nf = mesh.face_count();
    st.vertices = n;
    if (!q.is_set() || nf == 0 || !std::isfinite(q.step)) return out;
    st.applied = true;

    // Quantization much finer than the edges is invisible, and there the little it
    // could gain is outweighed by the risk of smoothing real detail away. Checked
    // first, as it costs one pass (interior edges count twice: the mean is the same
    // to within the boundary's share).
    {
        double total = 0;
        for (std::size_t e = 0; e < 3 * nf; ++e) {
            const Vec3f& a = mesh.positions[mesh.indices[e]];
            const Vec3f& b = mesh.positions[mesh.indices[e - e % 3 + (e % 3 + 1) % 3]];
            const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
            total += std::sqrt(dx * dx + dy * dy + dz * dz);
        }
        st.step_to_edge = total > 0 ? q.step / (total / double(3 * nf)) : 0;
        if (st.step_to_edge < options.min_step_to_edge) {
            st.too_fine = true;
            st.seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            return out;
        }
    }

    const Cells cells = make_cells(mesh, q);
    std::vector<Vec3d> x(n);
    for (std::size_t v = 0; v < n; ++v)
        x[v] = {mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z};
    const std::vector<std::uint32_t> twin = pair_half_edges(mesh);

    // Crease edges of the decoded mesh: boundary, non-manifold, or a dihedral angle
    // above options.crease_angle. Quantization tilts a face's normal by up to about atan(step / 2 /
    // height) (its smallest height); a dihedral angle counts as a crease only above the crease
    // angle plus both faces' tilts, so that coarse quantization of a fine mesh does
    // not make every vertex a corner.
    std::vector<Vec3d> normal(nf);
    std::vector<double> tilt(nf);
    for (std::size_t f = 0; f < nf; ++f) {
        const Vec3d& a = x[mesh.indices[3 * f]];
        const Vec3d& b = x[mesh.indices[3 * f + 1]];
        const Vec3d& c = x[mesh.indices[3 * f + 2]];
        const Vec3d nrm = cross(b - a, c - a);
        const double len = norm(nrm);
        normal[f] = len > 0 ? Vec3d{nrm.x / len, nrm.y / len, nrm.z / len} : Vec3d{};
        const double longest =
            std::sqrt(std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)}));
        tilt[f] = len > 0 ? std::atan(0.5 * q.step * longest / len) : M_PI;
    }
    auto is_crease = [&](std::size_t f, std::size_t g) {
        const double angle = std::acos(std::clamp(dot(normal[f], normal[g]), -1.0, 1.0));
        return angle > options.crease_angle + options.tilt_weight * (tilt[f] + tilt[g]);
    };
    // Each undirected edge once: a paired half-edge by its lower id, others alone.
    std::vector<std::uint8_t> crease_edge(3 * nf, 0);
    for (std::size_t e = 0; e < 3 * nf; ++e) {
        const std::uint32_t t = twin[e];
        if (t == kNone || (t > e && is_crease(e / 3, t / 3))) crease_edge[e] = 1;
    }
    std::vector<std::uint32_t> degree(n + 1, 0), crease_degree(n + 1, 0);
    auto for_each_edge = [&](auto&& visit) {
        for (std::size_t e = 0; e < 3 * nf; ++e) {
            const std::uint32_t t = twin[e];
            if (t != kNone && t < e) continue;
            const std::uint32_t a = mesh.indices[e], b = mesh.indices[e - e % 3 + (e % 3 + 1) % 3];
            if (a == b) continue;
            visit(a, b, crease_edge[e] != 0);
        }
    };
    for_each_edge([&](std::uint32_t a, std::uint32_t b, bool crease) {
        ++degree[a + 1];
        ++degree[b + 1];
        if (crease) {
            ++crease_degree[a + 1];
            ++crease_degree[b + 1];
            ++st.crease_edges;
        }
    });
    for (std::size_t v = 0; v < n; ++v) {
        degree[v + 1] += degree[v];
        crease_degree[v + 1] += crease_degree[v];
    }
    std::vector<std::uint32_t> ring(degree[n]), crease_ring(crease_degree[n]);
    {
        std::vector<std::uint32_t> fill(degree.begin(), degree.end() - 1),
            crease_fill(crease_degree.begin(), crease_degree.end() - 1);
        for_each_edge([&](std::uint32_t a, std::uint32_t b, bool crease) {
            ring[fill[a]++] = b;
            ring[fill[b]++] = a;
            if (crease) {
                crease_ring[crease_fill[a]++] = b;
                crease_ring[crease_fill[b]++] = a;
            }
        });
    }
    // What each vertex is smoothed with: its whole ring (no crease edge), its two
    // crease neighbours (a vertex on a crease line or boundary), or nothing (a corner:
    // one, or three or more, crease edges).
    std::vector<std::uint32_t> first(n), last(n);
    std::vector<const std::uint32_t*> list(n);
    for (std::size_t v = 0; v < n; ++v) {
        const std::uint32_t creases = crease_degree[v + 1] - crease_degree[v];
        if (creases == 0) {
            list[v] = ring.data();
            first[v] = degree[v];
            last[v] = degree[v + 1];
        } else {
            list[v] = crease_ring.data();
            first[v] = crease_degree[v];
            last[v] = creases == 2 ? crease_degree[v + 1] : crease_degree[v];
            st.feature_vertices += 1;
        }
    }
    // The sum of the positions a vertex is smoothed with (see above).
    auto neighbour_sum = [&](std::size_t v) {
        Vec3d sum{};
        for (std::uint32_t i = first[v]; i < last[v]; ++i) {
            const Vec3d& u = x[list[v][i]];
            sum.x += u.x;
            sum.y += u.y;
            sum.z += u.z;
        }
        return sum;
    };

    // How much of the local roughness quantization explains (a Wiener-like gain):
    // noise alone gives the normal component of the umbrella vector (neighbours'
    // mean minus the vertex) a variance of step^2 / 12 * (1 + 1 / k). Where the
    // decoded mesh is rougher than that (fine quantization of real detail) the move
    // is scaled down by noise / roughness, so restoring never trades detail for
    // smoothness. Roughness is averaged over the vertex's ring.
    std::vector<double> gain(n, 1.0);
    if (options.adaptive) {
        std::vector<Vec3d> vn(n);
        for (std::size_t f = 0; f < nf; ++f)
            for (int k = 0; k < 3; ++k) {
                Vec3d& t = vn[mesh.indices[3 * f + k]];
                t.x += normal[f].x;
                t.y += normal[f].y;
                t.z += normal[f].z;
            }
        std::vector<double> rough(n, 0.0), noise(n, 0.0);
        for (std::size_t v = 0; v < n; ++v) {
            const std::uint32_t k = last[v] - first[v];
            if (k == 0) continue;
            const Vec3d sum = neighbour_sum(v);
            const Vec3d lap{sum.x / k - x[v].x, sum.y / k - x[v].y, sum.z / k - x[v].z};
            // A vertex on a crease line moves across it in two directions: the whole
            // umbrella vector counts there.
            const double len = norm(vn[v]);
            const bool on_crease = list[v] != ring.data();
            const double d = len > 0 && !on_crease ? dot(lap, vn[v]) / len : 0;
            rough[v] = on_crease || len == 0 ? dot(lap, lap) : d * d;
            noise[v] = q.step * q.step / 12.0 * (1.0 + 1.0 / k) * (on_crease ? 3 : 1);
        }
        for (std::size_t v = 0; v < n; ++v) {
            if (last[v] == first[v]) continue;
            double r = rough[v], s = noise[v];
            for (std::uint32_t i = degree[v]; i < degree[v + 1]; ++i) {
                r += rough[ring[i]];
                s += noise[ring[i]];
            }
            gain[v] = std::min(
                1.0, std::pow(options.gain_slack * s / std::max(r, 1e-300), options.gain_power));
        }
    }

    // Taubin's lambda|mu steps (a low-pass filter that does not shrink), each one
    // projected into the cells.
    std::vector<Vec3d> delta(n);
    std::vector<double> inverse(n, 0.0);
    for (std::size_t v = 0; v < n; ++v)
        if (last[v] > first[v]) inverse[v] = 1.0 / double(last[v] - first[v]);
    const double tol = options.tolerance * q.step;
    for (int it = 0; it < options.max_iterations; ++it) {
        st.iterations = it + 1;
        double moved = 0;
        for (const double factor : {options.lambda, options.mu}) {
            for (std::size_t v = 0; v < n; ++v) {
                const std::uint32_t k = last[v] - first[v];
                if (k == 0) continue;
                const Vec3d sum = neighbour_sum(v);
                const double inv = inverse[v];
                delta[v] = {sum.x * inv - x[v].x, sum.y * inv - x[v].y, sum.z * inv - x[v].z};
            }
            for (std::size_t v = 0; v < n; ++v) {
                if (last[v] == first[v]) continue;
                double* p = &x[v].x;
                const double* d = &delta[v].x;
                const double w = factor * gain[v];
                for (int a = 0; a < 3; ++a) {
                    const double next =
                        std::clamp(p[a] + w * d[a], cells.lo[3 * v + a], cells.hi[3 * v + a]);
                    moved = std::max(moved, std::abs(next - p[a]));
                    p[a] = next;
                }
            }
        }
        if (moved < tol) break;
    }

    // Back to float; a coordinate whose float would leave the cell stays decoded.
    double sum = 0;
    for (std::size_t v = 0; v < n; ++v) {
        float* p = &out.mesh.positions[v].x;
        const float* d = &mesh.positions[v].x;
        const double* xv = &x[v].x;
        double move = 0;
        for (int a = 0; a < 3; ++a) {
            const float f = static_cast<float>(xv[a]);
            const bool inside =
                std::isfinite(f) && f >= cells.lo[3 * v + a] && f <= cells.hi[3 * v + a] &&
                (!q.has_grid || quantized_coordinate(q, a, f) == quantized_coordinate(q, a, d[a]));
            p[a] = inside ? f : d[a];
            move = std::max(move, std::abs(double(p[a]) - d[a]) / q.step);
        }
        if (move > 0) {
            ++st.moved;
            sum += move;
            st.max_move = std::max(st.max_move, move);
        }
    }
    st.mean_move = st.moved ? sum / double(st.moved) : 0;
    if (st.moved > 0 && options.recompute_normals && out.mesh.find(AttributeKind::Normal))
        recompute_normals(out.mesh, static_cast<float>(options.crease_angle));
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace meshpost
