// SPDX-License-Identifier: Apache-2.0
// AABB tree for closest-point queries. See bvh.h.
#include "quality/bvh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace meshpost::detail {
namespace {

Vec3d closest_on_segment(Vec3d p, Vec3d a, Vec3d b) noexcept {
    const Vec3d ab = b - a;
    const double len2 = dot(ab, ab);
    if (!(len2 > 0)) return a;
    const double t = std::clamp(dot(p - a, ab) / len2, 0.0, 1.0);
    return a + ab * t;
}

double distance2(Vec3d a, Vec3d b) noexcept {
    const Vec3d d = a - b;
    return dot(d, d);
}

}  // namespace

namespace {
// Inlined into the query loop (it is most of the query's work).
[[gnu::always_inline]] inline Vec3d closest_point_impl(Vec3d p, Vec3d a, Vec3d b,
                                                       Vec3d c) noexcept {
    // Ericson §5.1.5: classify p against the Voronoi regions of the vertices,
    // edges and face. Every division is guarded so a zero-area triangle falls
    // through to the closest of its edges.
    const Vec3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const Vec3d bp = p - b;
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) return a + ab * (d1 / (d1 - d3));
    const Vec3d cp = p - c;
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) return a + ac * (d2 / (d2 - d6));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0 && (d4 - d3) + (d5 - d6) > 0)
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    const double sum = va + vb + vc;
    if (sum > 0 && va >= 0 && vb >= 0 && vc >= 0) {
        const double v = vb / sum, w = vc / sum;
        return a + ab * v + ac * w;
    }
    // Degenerate (or rounding put p outside every region): the closest edge point.
    Vec3d best = closest_on_segment(p, a, b);
    double best_d2 = distance2(p, best);
    for (const Vec3d q : {closest_on_segment(p, b, c), closest_on_segment(p, c, a)}) {
        const double d2q = distance2(p, q);
        if (d2q < best_d2) {
            best_d2 = d2q;
            best = q;
        }
    }
    return best;
}
}  // namespace

Vec3d closest_point_on_triangle(Vec3d p, Vec3d a, Vec3d b, Vec3d c) noexcept {
    return closest_point_impl(p, a, b, c);
}

TriangleBvh::TriangleBvh(const Mesh& mesh) {
    const auto n = static_cast<std::uint32_t>(mesh.face_count());
    // Items carry their centroid so that partitioning moves contiguous data
    // instead of chasing indices (the build is memory-bound on large meshes).
    struct Item {
        float c[3];
        std::uint32_t face;
    };
    std::vector<Item> items(n);
    std::vector<std::array<float, 6>> box(n);  // lo xyz, hi xyz per face
    for (std::uint32_t f = 0; f < n; ++f) {
        const auto [i0, i1, i2] = mesh.face(f);
        const Vec3f& a = mesh.positions[i0];
        const Vec3f& b = mesh.positions[i1];
        const Vec3f& c = mesh.positions[i2];
        box[f] = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z}),
                  std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})};
        items[f].face = f;
        for (int k = 0; k < 3; ++k) items[f].c[k] = 0.5f * (box[f][k] + box[f][k + 3]);
    }
    order_.resize(n);
    if (n == 0) return;

    struct Task {
        std::uint32_t begin, end;
        std::uint32_t parent;  // node whose right child this is, or kInvalidIndex
    };
    nodes_.reserve(2 * (n / kLeafSize + 1));
    std::vector<Task> stack{{0, n, kInvalidIndex}};
    while (!stack.empty()) {
        const Task t = stack.back();
        stack.pop_back();
        const auto index = static_cast<std::uint32_t>(nodes_.size());
        if (t.parent != kInvalidIndex) nodes_[t.parent].right_or_first = index;
        Node node{};
        if (t.end - t.begin <= kLeafSize) {
            node.right_or_first = t.begin;
            node.count = t.end - t.begin;
            nodes_.push_back(node);
            continue;
        }
        // Node boxes are filled in bottom-up below; here only the centroids'
        // bounds are needed, to pick the split axis.
        float clo[3], chi[3];
        for (int k = 0; k < 3; ++k) {
            clo[k] = std::numeric_limits<float>::infinity();
            chi[k] = -std::numeric_limits<float>::infinity();
        }
        for (std::uint32_t i = t.begin; i < t.end; ++i) {
            for (int k = 0; k < 3; ++k) {
                clo[k] = std::min(clo[k], items[i].c[k]);
                chi[k] = std::max(chi[k], items[i].c[k]);
            }
        }
        int axis = 0;
        for (int k = 1; k < 3; ++k)
            if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
        const std::uint32_t mid = t.begin + (t.end - t.begin) / 2;
        // Ties broken by face index: the partition is fully determined.
        std::nth_element(items.begin() + t.begin, items.begin() + mid, items.begin() + t.end,
                         [axis](const Item& x, const Item& y) {
                             return x.c[axis] < y.c[axis] ||
                                    (x.c[axis] == y.c[axis] && x.face < y.face);
                         });
        node.count = 0;
        nodes_.push_back(node);
        stack.push_back({mid, t.end, index});
        stack.push_back({t.begin, mid, kInvalidIndex});
    }
    for (std::uint32_t i = 0; i < n; ++i) order_[i] = items[i].face;

    // Children come after their parent (depth-first order), so a reverse sweep
    // sees both children of a node before the node.
    for (std::size_t i = nodes_.size(); i-- > 0;) {
        Node& node = nodes_[i];
        for (int k = 0; k < 3; ++k) {
            node.lo[k] = std::numeric_limits<float>::infinity();
            node.hi[k] = -std::numeric_limits<float>::infinity();
        }
        auto grow = [&node](const float* lo, const float* hi) {
            for (int k = 0; k < 3; ++k) {
                node.lo[k] = std::min(node.lo[k], lo[k]);
                node.hi[k] = std::max(node.hi[k], hi[k]);
            }
        };
        if (node.count > 0) {
            for (std::uint32_t j = node.right_or_first; j < node.right_or_first + node.count; ++j)
                grow(&box[order_[j]][0], &box[order_[j]][3]);
        } else {
            grow(nodes_[i + 1].lo, nodes_[i + 1].hi);
            grow(nodes_[node.right_or_first].lo, nodes_[node.right_or_first].hi);
        }
    }

    slot_.resize(n);
    tris_.resize(std::size_t{9} * n);
    for (std::uint32_t s = 0; s < n; ++s) {
        const std::uint32_t f = order_[s];
        slot_[f] = s;
        const auto idx = mesh.face(f);
        for (int k = 0; k < 3; ++k) {
            const Vec3f& p = mesh.positions[idx[k]];
            tris_[9 * std::size_t{s} + 3 * k + 0] = p.x;
            tris_[9 * std::size_t{s} + 3 * k + 1] = p.y;
            tris_[9 * std::size_t{s} + 3 * k + 2] = p.z;
        }
    }
}

[[gnu::always_inline]] inline double TriangleBvh::box_distance2(const Node& n,
                                                                Vec3d p) const noexcept {
    // In double: float boxes, but the point and the running best are double.
    const double dx = std::max({0.0, double(n.lo[0]) - p.x, p.x - double(n.hi[0])});
    const double dy = std::max({0.0, double(n.lo[1]) - p.y, p.y - double(n.hi[1])});
    const double dz = std::max({0.0, double(n.lo[2]) - p.z, p.z - double(n.hi[2])});
    return dx * dx + dy * dy + dz * dz;
}

[[gnu::always_inline]] inline void TriangleBvh::test_triangle(std::uint32_t slot, Vec3d p,
                                                              Hit& best) const noexcept {
    const float* t = &tris_[9 * std::size_t{slot}];
    const Vec3d q =
        closest_point_impl(p, {t[0], t[1], t[2]}, {t[3], t[4], t[5]}, {t[6], t[7], t[8]});
    const double d2 = distance2(p, q);
    // Ties go to the lower face index, so the answer does not depend on the hint.
    if (d2 < best.distance2 || (d2 == best.distance2 && order_[slot] < best.face)) {
        best.distance2 = d2;
        best.point = q;
        best.face = order_[slot];
    }
}

TriangleBvh::Hit TriangleBvh::closest(Vec3d p, std::uint32_t hint) const noexcept {
    Hit best;
    best.distance2 = std::numeric_limits<double>::infinity();
    if (nodes_.empty()) return best;
    if (hint < slot_.size()) test_triangle(slot_[hint], p, best);

    // Depth-first, nearer child first; a node is skipped once its box is farther
    // than the best hit so far. The depth of a median-split tree is < 64 for
    // any 32-bit face count, so the stack cannot overflow (64 + one per level).
    struct Entry {
        std::uint32_t node;
        double d2;
    };
    Entry stack[128];
    int top = 0;
    stack[top++] = {0, box_distance2(nodes_[0], p)};
    while (top > 0) {
        const Entry e = stack[--top];
        if (e.d2 > best.distance2) continue;
        const Node& n = nodes_[e.node];
        if (n.count > 0) {
            for (std::uint32_t i = 0; i < n.count; ++i)
                test_triangle(n.right_or_first + i, p, best);
            continue;
        }
        const std::uint32_t l = e.node + 1, r = n.right_or_first;
        const double dl = box_distance2(nodes_[l], p), dr = box_distance2(nodes_[r], p);
        if (dl <= dr) {
            if (dr <= best.distance2) stack[top++] = {r, dr};
            if (dl <= best.distance2) stack[top++] = {l, dl};
        } else {
            if (dl <= best.distance2) stack[top++] = {l, dl};
            if (dr <= best.distance2) stack[top++] = {r, dr};
        }
    }
    return best;
}

}  // namespace meshpost::detail
