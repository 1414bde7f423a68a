// SPDX-License-Identifier: Apache-2.0
// Surface distance by dense sampling and exact closest points (see quality.h).
//
// Sampling is deterministic and independent of the thread count: the N area
// samples are allotted to faces systematically (face f gets
// floor(N * A(<=f) / A) - floor(N * A(<f) / A) samples, A(<=f) the running area),
// each face draws its points from its own generator seeded by (seed, f), and the
// work is cut into fixed chunks whose partial sums are combined in chunk order.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <tuple>

#include "meshpost/quality.h"
#include "quality/bvh.h"

namespace meshpost {
namespace {

using detail::Vec3d;

constexpr std::size_t kChunkFaces = 2048;
constexpr std::size_t kChunkVertices = 8192;
constexpr double kRadToDeg = 57.29577951308232;

/// splitmix64 (Steele, Lea, Flood 2014): small, fast and good enough to place samples.
struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() noexcept {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() noexcept { return double(next() >> 11) * 0x1.0p-53; }
};

/// A sample among the farthest of its chunk, kept for local refinement: the
/// parameters place it on its face (barycentric u, v of corners 1 and 2) or on a
/// face edge (t along edge 3f + k), `step` is the sample spacing there.
struct Candidate {
    double d = 0;
    bool on_edge = false;
    std::size_t element = 0;  // face, or face edge 3f + k
    double u = 0, v = 0, step = 0;
};

constexpr std::size_t kCandidates = 32;

bool farther(const Candidate& a, const Candidate& b) {
    return std::tie(a.d, b.on_edge, b.element, b.u, b.v) >
           std::tie(b.d, a.on_edge, a.element, a.u, a.v);
}

struct Partial {
    double max = 0;
    std::vector<Candidate> top;  // the kCandidates farthest area and edge samples
    std::size_t nearest = 0;     // index of the nearest of `top` once it is full
    double sum = 0, sum2 = 0;
    double normal_sum = 0, normal_max = 0;
    std::size_t count = 0, normal_count = 0, vertex_count = 0, edge_count = 0;
};

struct Surface {
    const Mesh* mesh = nullptr;
    std::vector<double> running_area;  // running_area[f] = area of faces < f; size F + 1
    std::vector<Vec3d> normal;         // unit face normals, 0 for zero-area faces
    std::vector<double>
        running_length;  // over the 3F face edges (3f + k: corner k to k+1); size 3F + 1
};

Surface make_surface(const Mesh& m) {
    Surface s;
    s.mesh = &m;
    const std::size_t n = m.face_count();
    s.running_area.resize(n + 1);
    s.normal.resize(n);
    double total = 0;
    for (std::size_t f = 0; f < n; ++f) {
        const auto [i0, i1, i2] = m.face(f);
        const Vec3d a = detail::to_d(m.positions[i0]);
        const Vec3d c = cross(detail::to_d(m.positions[i1]) - a, detail::to_d(m.positions[i2]) - a);
        const double len = norm(c);
        s.running_area[f] = total;
        total += 0.5 * len;
        s.normal[f] = len > 0 ? c * (1.0 / len) : Vec3d{};
    }
    s.running_area[n] = total;
    s.running_length.resize(3 * n + 1);
    double length = 0;
    for (std::size_t f = 0; f < n; ++f) {
        const auto idx = m.face(f);
        for (int k = 0; k < 3; ++k) {
            const Vec3d d =
                detail::to_d(m.positions[idx[(k + 1) % 3]]) - detail::to_d(m.positions[idx[k]]);
            s.running_length[3 * f + k] = length;
            length += norm(d);
        }
    }
    s.running_length[3 * n] = length;
    return s;
}

std::size_t samples_before(const Surface& s, std::size_t f, std::size_t n) {
    const double total = s.running_area.back();
    if (f >= s.mesh->face_count()) return n;
    return static_cast<std::size_t>(std::floor(double(n) * (s.running_area[f] / total)));
}

/// Keeps the kCandidates farthest samples; O(1) for a sample nearer than all of
/// them, O(kCandidates) when one is replaced.
void keep(Partial& p, const Candidate& c) {
    if (p.top.size() < kCandidates) {
        p.top.push_back(c);
        if (p.top.size() == kCandidates)
            p.nearest = static_cast<std::size_t>(
                std::max_element(p.top.begin(), p.top.end(), farther) - p.top.begin());
        return;
    }
    if (!farther(c, p.top[p.nearest])) return;
    p.top[p.nearest] = c;
    p.nearest = static_cast<std::size_t>(std::max_element(p.top.begin(), p.top.end(), farther) -
                                         p.top.begin());
}

void add_sample(Partial& p, double d, const Vec3d& sample_normal, const Vec3d& hit_normal) {
    p.max = std::max(p.max, d);
    p.sum += d;
    p.sum2 += d * d;
    ++p.count;
    if (dot(hit_normal, hit_normal) > 0 && dot(sample_normal, sample_normal) > 0) {
        const double angle =
            std::acos(std::clamp(dot(sample_normal, hit_normal), -1.0, 1.0)) * kRadToDeg;
        p.normal_sum += angle;
        p.normal_max = std::max(p.normal_max, angle);
        ++p.normal_count;
    }
}

std::size_t edge_samples_before(const Surface& s, std::size_t e, std::size_t n) {
    const double total = s.running_length.back();
    if (e + 1 >= s.running_length.size()) return n;
    if (!(total > 0)) return 0;
    return static_cast<std::size_t>(std::floor(double(n) * (s.running_length[e] / total)));
}

/// Spreads the low 21 bits of x to every third bit.
std::uint64_t spread3(std::uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffull;
    x = (x | x << 16) & 0x1f0000ff0000ffull;
    x = (x | x << 8) & 0x100f00f00f00f00full;
    x = (x | x << 4) & 0x10c30c30c30c30c3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
}

/// The given ids sorted along a Morton (Z-order) curve of their points: queries
/// made in this order walk the same parts of the tree one after another (cache
/// locality, good hints). Ties keep id order, so the order is deterministic.
std::vector<std::uint32_t> morton_order(std::vector<std::uint32_t> ids,
                                        const std::vector<Vec3f>& points) {
    const Bounds b = bounds(points);
    const double ext[3] = {double(b.max.x) - b.min.x, double(b.max.y) - b.min.y,
                           double(b.max.z) - b.min.z};
    auto cell = [&](float v, float lo, double e) {
        return e > 0 ? static_cast<std::uint64_t>(std::clamp((double(v) - lo) / e, 0.0, 1.0) *
                                                  2097151.0)
                     : 0;
    };
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
    keyed.reserve(ids.size());
    for (const std::uint32_t i : ids) {
        const Vec3f& p = points[i];
        keyed.emplace_back(spread3(cell(p.x, b.min.x, ext[0])) |
                               spread3(cell(p.y, b.min.y, ext[1])) << 1 |
                               spread3(cell(p.z, b.min.z, ext[2])) << 2,
                           i);
    }
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = keyed[k].second;
    return ids;
}

/// Area samples, then edge samples, of the given faces.
Partial sample_faces(const Surface& from, const Surface& to, const detail::TriangleBvh& bvh,
                     std::span<const std::uint32_t> faces, std::size_t n, std::size_t n_edge,
                     std::uint64_t seed) {
    Partial p;
    const Mesh& m = *from.mesh;
    std::uint32_t hint = kInvalidIndex;
    for (const std::uint32_t f : faces) {
        const std::size_t k = samples_before(from, f + 1, n) - samples_before(from, f, n);
        const auto idx = m.face(f);
        const Vec3d a = detail::to_d(m.positions[idx[0]]);
        const Vec3d b = detail::to_d(m.positions[idx[1]]);
        const Vec3d c = detail::to_d(m.positions[idx[2]]);
        if (k > 0) {
            SplitMix64 rng{seed ^ (0x632be59bd9b4e019ull * (std::uint64_t{f} + 1))};
            for (std::size_t s = 0; s < k; ++s) {
                // Uniform on the triangle (Osada et al. 2002):
                // P = (1 - sqrt r1) A + sqrt r1 (1 - r2) B + sqrt r1 r2 C.
                const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
                const Vec3d q = a * (1 - r1) + b * (r1 * (1 - r2)) + c * (r1 * r2);
                const auto hit = bvh.closest(q, hint);
                hint = hit.face;
                const double d = std::sqrt(hit.distance2);
                add_sample(p, d, from.normal[f], to.normal[hit.face]);
                keep(p, {d, false, f, r1 * (1 - r2), r1 * r2, 1 / std::sqrt(double(k))});
            }
        }
        // Edge samples (max only), evenly spaced: the farthest point of a surface
        // is often on an edge (a boundary across a hole, a crease), where area
        // samples thin out.
        if (n_edge == 0) continue;
        for (std::size_t j = 0; j < 3; ++j) {
            const std::size_t e = 3 * std::size_t{f} + j;
            const std::size_t ke =
                edge_samples_before(from, e + 1, n_edge) - edge_samples_before(from, e, n_edge);
            const Vec3d e0 = j == 0 ? a : j == 1 ? b : c;
            const Vec3d d = (j == 0 ? b : j == 1 ? c : a) - e0;
            for (std::size_t i = 0; i < ke; ++i) {
                const double t = (double(i) + 0.5) / double(ke);
                const auto hit = bvh.closest(e0 + d * t, hint);
                hint = hit.face;
                const double dist = std::sqrt(hit.distance2);
                p.max = std::max(p.max, dist);
                keep(p, {dist, true, e, t, 0, 1 / double(ke)});
            }
            p.edge_count += ke;
        }
    }
    return p;
}

Partial sample_vertices(const Mesh& m, std::span<const std::uint32_t> vertices,
                        const detail::TriangleBvh& bvh) {
    Partial p;
    std::uint32_t hint = kInvalidIndex;
    for (const std::uint32_t v : vertices) {
        const auto hit = bvh.closest(detail::to_d(m.positions[v]), hint);
        hint = hit.face;
        p.max = std::max(p.max, std::sqrt(hit.distance2));
        ++p.vertex_count;
    }
    return p;
}

/// Hill-climbs a candidate's parameters (pattern search, halving the step when no
/// neighbour is farther) to sharpen the maximum between samples. Every point
/// tried lies on the sampled surface, so the result never exceeds the true
/// one-sided Hausdorff distance.
double climb(const Mesh& m, const detail::TriangleBvh& bvh, const Candidate& c) {
    const std::size_t f = c.on_edge ? c.element / 3 : c.element;
    const auto idx = m.face(f);
    Vec3d a, b, d2;
    if (c.on_edge) {
        a = detail::to_d(m.positions[idx[c.element % 3]]);
        b = detail::to_d(m.positions[idx[(c.element % 3 + 1) % 3]]) - a;
    } else {
        a = detail::to_d(m.positions[idx[0]]);
        b = detail::to_d(m.positions[idx[1]]) - a;
        d2 = detail::to_d(m.positions[idx[2]]) - a;
    }
    std::uint32_t hint = kInvalidIndex;
    auto distance = [&](double u, double v) {
        const Vec3d q = c.on_edge ? a + b * u : a + b * u + d2 * v;
        const auto hit = bvh.closest(q, hint);
        hint = hit.face;
        return std::sqrt(hit.distance2);
    };
    static constexpr double kMoves[6][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, -1}, {-1, 1}};
    double best = c.d, u = c.u, v = c.v, step = c.step;
    for (int it = 0; it < 24; ++it) {
        bool moved = false;
        for (int k = 0; k < (c.on_edge ? 2 : 6); ++k) {
            const double nu = u + kMoves[k][0] * step, nv = c.on_edge ? 0 : v + kMoves[k][1] * step;
            if (nu < 0 || nv < 0 || nu > 1 || nu + nv > 1) continue;
            const double dn = distance(nu, nv);
            if (dn > best) {
                best = dn;
                u = nu;
                v = nv;
                moved = true;
            }
        }
        if (!moved) step *= 0.5;
    }
    return best;
}

DirectedDistance directed(const Surface& from, const Surface& to, const detail::TriangleBvh& bvh,
                          const QualityOptions& options, unsigned threads) {
    const Mesh& m = *from.mesh;
    const std::size_t faces = m.face_count();
    const std::size_t n = options.samples > 0
                              ? options.samples
                              : std::clamp<std::size_t>(10 * faces, 200'000, 1'000'000);
    const std::size_t n_edge = options.sample_edges ? n / 4 : 0;
    // Faces by centroid and referenced vertices, each along a Morton curve.
    std::vector<Vec3f> centroid(faces);
    for (std::size_t f = 0; f < faces; ++f) {
        const auto [i0, i1, i2] = m.face(f);
        const Vec3f &a = m.positions[i0], &b = m.positions[i1], &c = m.positions[i2];
        centroid[f] = {(a.x + b.x + c.x) / 3, (a.y + b.y + c.y) / 3, (a.z + b.z + c.z) / 3};
    }
    std::vector<std::uint32_t> ids(faces);
    for (std::size_t f = 0; f < faces; ++f) ids[f] = static_cast<std::uint32_t>(f);
    const std::vector<std::uint32_t> face_order = morton_order(std::move(ids), centroid);
    std::vector<std::uint32_t> vertex_order;
    if (options.sample_vertices) {
        std::vector<bool> used(m.vertex_count(), false);
        for (const std::uint32_t i : m.indices) used[i] = true;
        std::vector<std::uint32_t> referenced;
        for (std::uint32_t v = 0; v < m.vertex_count(); ++v)
            if (used[v]) referenced.push_back(v);
        vertex_order = morton_order(std::move(referenced), m.positions);
    }
    const std::size_t face_chunks = (faces + kChunkFaces - 1) / kChunkFaces;
    const std::size_t vertex_chunks = (vertex_order.size() + kChunkVertices - 1) / kChunkVertices;
    const std::size_t items = face_chunks + vertex_chunks;
    std::vector<Partial> partial(items);
    std::atomic<std::size_t> next{0};
    auto work = [&] {
        for (std::size_t i = next++; i < items; i = next++) {
            if (i < face_chunks) {
                const std::size_t begin = i * kChunkFaces,
                                  end = std::min(faces, begin + kChunkFaces);
                partial[i] =
                    sample_faces(from, to, bvh, std::span(face_order).subspan(begin, end - begin),
                                 n, n_edge, options.seed);
            } else {
                const std::size_t begin = (i - face_chunks) * kChunkVertices;
                const std::size_t end = std::min(vertex_order.size(), begin + kChunkVertices);
                partial[i] =
                    sample_vertices(m, std::span(vertex_order).subspan(begin, end - begin), bvh);
            }
        }
    };
    const unsigned t = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(items)));
    std::vector<std::thread> pool;
    for (unsigned k = 1; k < t; ++k) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();

    Partial total;
    for (const Partial& p : partial) {
        total.max = std::max(total.max, p.max);
        total.sum += p.sum;
        total.sum2 += p.sum2;
        total.count += p.count;
        total.normal_sum += p.normal_sum;
        total.normal_max = std::max(total.normal_max, p.normal_max);
        total.normal_count += p.normal_count;
        total.vertex_count += p.vertex_count;
        total.edge_count += p.edge_count;
    }
    for (const Partial& p : partial) total.top.insert(total.top.end(), p.top.begin(), p.top.end());
    std::sort(total.top.begin(), total.top.end(), farther);
    if (total.top.size() > kCandidates) total.top.resize(kCandidates);
    double refined = 0;
    for (const Candidate& c : total.top) refined = std::max(refined, climb(m, bvh, c));

    DirectedDistance d;
    d.max = std::max(total.max, refined);
    d.max_refinement = d.max - total.max;
    d.area_samples = total.count;
    d.vertex_samples = total.vertex_count;
    d.edge_samples = total.edge_count;
    if (total.count > 0) {
        d.mean = total.sum / double(total.count);
        d.rms = std::sqrt(total.sum2 / double(total.count));
    }
    if (total.normal_count > 0) d.normal_mean_deg = total.normal_sum / double(total.normal_count);
    d.normal_max_deg = total.normal_max;
    return d;
}

Status check(const Mesh& m, const char* which) {
    const Status s = validate(m);
    if (!s)
        return make_error(ErrorCode::InvalidMesh,
                          std::string("mesh ") + which + ": " + s.error().message);
    if (m.face_count() == 0)
        return make_error(ErrorCode::InvalidMesh, std::string("mesh ") + which + " has no faces");
    return Ok{};
}

}  // namespace

Result<QualityReport> compare(const Mesh& a, const Mesh& b, const QualityOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    MESHPOST_TRY(check(a, "A"));
    MESHPOST_TRY(check(b, "B"));
    const Surface sa = make_surface(a), sb = make_surface(b);
    if (!(sa.running_area.back() > 0))
        return make_error(ErrorCode::InvalidMesh, "mesh A has zero area");
    if (!(sb.running_area.back() > 0))
        return make_error(ErrorCode::InvalidMesh, "mesh B has zero area");
    const unsigned threads =
        options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());

    QualityReport r;
    r.vertices_a = a.vertex_count();
    r.faces_a = a.face_count();
    r.vertices_b = b.vertex_count();
    r.faces_b = b.face_count();
    r.diagonal = bounds(a.positions).diagonal();
    // Both trees are built at once when there is a second thread.
    std::optional<detail::TriangleBvh> bvh_a, bvh_b;
    if (threads > 1) {
        std::thread other([&] { bvh_a.emplace(a); });
        bvh_b.emplace(b);
        other.join();
    } else {
        bvh_a.emplace(a);
        bvh_b.emplace(b);
    }
    r.a_to_b = directed(sa, sb, *bvh_b, options, threads);
    r.b_to_a = directed(sb, sa, *bvh_a, options, threads);
    r.hausdorff = std::max(r.a_to_b.max, r.b_to_a.max);
    r.mean = 0.5 * (r.a_to_b.mean + r.b_to_a.mean);
    r.rms = std::sqrt(0.5 * (r.a_to_b.rms * r.a_to_b.rms + r.b_to_a.rms * r.b_to_a.rms));
    r.normal_mean_deg = 0.5 * (r.a_to_b.normal_mean_deg + r.b_to_a.normal_mean_deg);
    r.normal_max_deg = std::max(r.a_to_b.normal_max_deg, r.b_to_a.normal_max_deg);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

Result<QualityReport> compare(const Scene& a, const Scene& b, const QualityOptions& options) {
    MESHPOST_ASSIGN_OR_RETURN(const Mesh fa, flatten(a, {.keep_attributes = false}));
    MESHPOST_ASSIGN_OR_RETURN(const Mesh fb, flatten(b, {.keep_attributes = false}));
    return compare(fa, fb, options);
}

}  // namespace meshpost
