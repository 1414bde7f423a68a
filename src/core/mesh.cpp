// SPDX-License-Identifier: Apache-2.0
// Mesh utilities: validation, degenerate-face removal, normals.
#include "meshpost/mesh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <unordered_map>

#include "core/huge_pages.h"
#include "core/math.h"

namespace meshpost {

const AttributeChannel* Mesh::find(AttributeKind kind) const noexcept {
    for (const auto& a : attributes)
        if (a.kind == kind) return &a;
    return nullptr;
}
AttributeChannel* Mesh::find(AttributeKind kind) noexcept {
    for (auto& a : attributes)
        if (a.kind == kind) return &a;
    return nullptr;
}
const AttributeChannel* Mesh::find(std::string_view name) const noexcept {
    for (const auto& a : attributes)
        if (a.name == name) return &a;
    return nullptr;
}

double Bounds::diagonal() const noexcept {
    const double dx = double(max.x) - min.x, dy = double(max.y) - min.y, dz = double(max.z) - min.z;
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Bounds bounds(std::span<const Vec3f> points) noexcept {
    Bounds b;
    if (points.empty()) return b;
    b.min = b.max = points[0];
    for (const Vec3f& p : points) {
        b.min.x = std::min(b.min.x, p.x);
        b.min.y = std::min(b.min.y, p.y);
        b.min.z = std::min(b.min.z, p.z);
        b.max.x = std::max(b.max.x, p.x);
        b.max.y = std::max(b.max.y, p.y);
        b.max.z = std::max(b.max.z, p.z);
    }
    return b;
}

Status validate(const Mesh& mesh) {
    if (mesh.indices.size() % 3 != 0)
        return make_error(
            ErrorCode::InvalidMesh,
            "index count " + std::to_string(mesh.indices.size()) + " is not a multiple of 3");
    const std::size_t n = mesh.positions.size();
    for (std::size_t i = 0; i < mesh.indices.size(); ++i)
        if (mesh.indices[i] >= n)
            return make_error(ErrorCode::InvalidMesh,
                              "face " + std::to_string(i / 3) + " corner " + std::to_string(i % 3) +
                                  " index " + std::to_string(mesh.indices[i]) + " is past the " +
                                  std::to_string(n) + " vertices");
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3f& p = mesh.positions[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            return make_error(ErrorCode::InvalidMesh,
                              "position " + std::to_string(i) + " is not finite");
    }
    const std::size_t faces = mesh.face_count();
    for (const AttributeChannel& a : mesh.attributes) {
        if (a.components < 1 || a.components > 4 || a.values.size() % a.components != 0)
            return make_error(ErrorCode::InvalidMesh,
                              "attribute " + a.name + " has a bad component count");
        const std::size_t values = a.value_count();
        std::size_t expected_indices = 0;
        switch (a.binding) {
            case Binding::PerVertex:
                if (values != n)
                    return make_error(ErrorCode::InvalidMesh, "per-vertex attribute " + a.name +
                                                                  " has " + std::to_string(values) +
                                                                  " values for " +
                                                                  std::to_string(n) + " vertices");
                break;
            case Binding::PerFace:
                expected_indices = faces;
                break;
            case Binding::PerCorner:
                expected_indices = 3 * faces;
                break;
        }
        if (a.binding != Binding::PerVertex) {
            if (a.indices.size() != expected_indices)
                return make_error(ErrorCode::InvalidMesh, "attribute " + a.name + " has " +
                                                              std::to_string(a.indices.size()) +
                                                              " indices, expected " +
                                                              std::to_string(expected_indices));
            for (std::size_t i = 0; i < a.indices.size(); ++i)
                if (a.indices[i] >= values)
                    return make_error(ErrorCode::InvalidMesh,
                                      "attribute " + a.name + " index " + std::to_string(i) +
                                          " = " + std::to_string(a.indices[i]) + " is past its " +
                                          std::to_string(values) + " values");
        }
        for (std::size_t i = 0; i < a.values.size(); ++i)
            if (!std::isfinite(a.values[i]))
                return make_error(ErrorCode::InvalidMesh, "attribute " + a.name + " value " +
                                                              std::to_string(i / a.components) +
                                                              " is not finite");
    }
    return Ok{};
}

std::size_t drop_index_degenerate_faces(Mesh& mesh) {
    const std::size_t faces = mesh.face_count();
    std::size_t kept = 0;
    for (std::size_t f = 0; f < faces; ++f) {
        const auto [a, b, c] = mesh.face(f);
        if (a == b || b == c || c == a) continue;
        for (int k = 0; k < 3; ++k) mesh.indices[3 * kept + k] = mesh.indices[3 * f + k];
        for (AttributeChannel& ch : mesh.attributes) {
            if (ch.binding == Binding::PerFace) ch.indices[kept] = ch.indices[f];
            if (ch.binding == Binding::PerCorner)
                for (int k = 0; k < 3; ++k) ch.indices[3 * kept + k] = ch.indices[3 * f + k];
        }
        ++kept;
    }
    mesh.indices.resize(3 * kept);
    for (AttributeChannel& ch : mesh.attributes) {
        if (ch.binding == Binding::PerFace) ch.indices.resize(kept);
        if (ch.binding == Binding::PerCorner) ch.indices.resize(3 * kept);
    }
    return faces - kept;
}

namespace {
// A float's bits with -0 as +0, so that equal values have equal bits.
std::uint32_t equal_bits(float v) {
    const float z = v == 0 ? 0.0f : v;
    std::uint32_t b = 0;
    std::memcpy(&b, &z, sizeof b);
    return b;
}

// A grid cell, and a hash of the per-vertex attribute values: only vertices with
// equal attributes may merge, so they alone share a chain. Kept vertices of one
// chain are then more than eps apart, so a cell's chain stays short (a cube of
// side eps holds few such points) whatever eps and the attributes are.
struct Cell {
    std::int64_t x, y, z;
    std::uint64_t attributes;
    friend bool operator==(const Cell&, const Cell&) = default;
};
struct CellHash {
    std::size_t operator()(const Cell& c) const noexcept {
        std::uint64_t h = static_cast<std::uint64_t>(c.x) * 0x9E3779B97F4A7C15ull;
        h ^= static_cast<std::uint64_t>(c.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
        h ^= static_cast<std::uint64_t>(c.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
        h ^= c.attributes + (h << 6) + (h >> 2);
        return static_cast<std::size_t>(h);
    }
};
}  // namespace

Result<WeldReport> weld_vertices(Mesh& mesh, double eps) {
    if (!(eps >= 0) || !std::isfinite(eps))
        return make_error(ErrorCode::Usage,
                          "weld distance must be finite and >= 0, not " + std::to_string(eps));
    WeldReport report;
    const std::size_t nv = mesh.vertex_count();
    report.vertices_before = report.vertices_after = nv;
    if (nv == 0) return report;
    for (const std::uint32_t i : mesh.indices)
        if (i >= nv)
            return make_error(ErrorCode::InvalidMesh, "weld: index " + std::to_string(i) +
                                                          " is past the " + std::to_string(nv) +
                                                          " vertices");
    // Grid cells of size eps (eps = 0: the position itself, -0 as +0); the cell
    // coordinates are range-checked before the cast (ROBUSTNESS.md N5).
    constexpr double kMaxCell = 4.0e18;  // well inside int64
    auto cell_of = [&](const Vec3f& p, Cell& c) {
        if (eps == 0) {
            c = {equal_bits(p.x), equal_bits(p.y), equal_bits(p.z), 0};
            return true;
        }
        const double q[3] = {std::floor(p.x / eps), std::floor(p.y / eps), std::floor(p.z / eps)};
        for (const double v : q)
            if (!(std::fabs(v) < kMaxCell)) return false;
        c = {static_cast<std::int64_t>(q[0]), static_cast<std::int64_t>(q[1]),
             static_cast<std::int64_t>(q[2]), 0};
        return true;
    };
    std::vector<const AttributeChannel*> per_vertex;
    for (const AttributeChannel& ch : mesh.attributes)
        if (ch.binding == Binding::PerVertex) per_vertex.push_back(&ch);
    auto same_attributes = [&](std::size_t a, std::size_t b) {
        for (const AttributeChannel* ch : per_vertex) {
            const auto va = ch->value(a), vb = ch->value(b);
            if (!std::equal(va.begin(), va.end(), vb.begin())) return false;
        }
        return true;
    };
    auto within = [&](const Vec3f& a, const Vec3f& b) {
        if (eps == 0) return a == b;
        const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
        return dx * dx + dy * dy + dz * dz <= eps * eps;
    };
    // Kept vertices per cell: the cell's first kept vertex, then a chain.
    std::unordered_map<Cell, std::uint32_t, CellHash> head;
    head.reserve(nv);
    std::vector<std::uint32_t> chain(nv, kInvalidIndex), target(nv);
    std::vector<Cell> cells(nv);
    for (std::size_t v = 0; v < nv; ++v) {
        if (!cell_of(mesh.positions[v], cells[v]))
            return make_error(ErrorCode::Usage, "weld distance " + std::to_string(eps) +
                                                    " is too small for coordinates like vertex " +
                                                    std::to_string(v) + "'s");
        std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a over the values' bits
        for (const AttributeChannel* ch : per_vertex)
            for (const float x : ch->value(v)) h = (h ^ equal_bits(x)) * 0x100000001b3ull;
        cells[v].attributes = h;
    }
    const int reach = eps == 0 ? 0 : 1;
    for (std::size_t v = 0; v < nv; ++v) {
        const Cell c = cells[v];
        std::uint32_t best = kInvalidIndex;
        for (int dx = -reach; dx <= reach; ++dx)
            for (int dy = -reach; dy <= reach; ++dy)
                for (int dz = -reach; dz <= reach; ++dz) {
                    const auto it = head.find(Cell{c.x + dx, c.y + dy, c.z + dz, c.attributes});
                    if (it == head.end()) continue;
                    for (std::uint32_t k = it->second; k != kInvalidIndex && k < best; k = chain[k])
                        if (within(mesh.positions[v], mesh.positions[k]) && same_attributes(v, k))
                            best = k;
                }
        if (best != kInvalidIndex) {
            target[v] = best;
            continue;
        }
        target[v] = static_cast<std::uint32_t>(v);
        // Chains run from the lowest kept index up: v is the highest so far.
        auto [it, inserted] = head.try_emplace(c, static_cast<std::uint32_t>(v));
        if (!inserted) {
            std::uint32_t k = it->second;
            while (chain[k] != kInvalidIndex) k = chain[k];
            chain[k] = static_cast<std::uint32_t>(v);
        }
    }
    // Compact the kept vertices (in order) and remap the faces.
    std::vector<std::uint32_t> new_index(nv, kInvalidIndex);
    std::uint32_t kept = 0;
    for (std::size_t v = 0; v < nv; ++v)
        if (target[v] == v) {
            new_index[v] = kept;
            mesh.positions[kept] = mesh.positions[v];
            for (AttributeChannel& ch : mesh.attributes)
                if (ch.binding == Binding::PerVertex)
                    std::copy_n(
                        ch.values.begin() + std::ptrdiff_t(v * ch.components), ch.components,
                        ch.values.begin() + std::ptrdiff_t(std::size_t(kept) * ch.components));
            ++kept;
        }
    mesh.positions.resize(kept);
    for (AttributeChannel& ch : mesh.attributes)
        if (ch.binding == Binding::PerVertex) ch.values.resize(std::size_t(kept) * ch.components);
    for (std::uint32_t& i : mesh.indices) i = new_index[target[i]];
    report.vertices_after = kept;
    report.faces_dropped = kept < nv ? drop_index_degenerate_faces(mesh) : 0;
    return report;
}

namespace {
using detail::Vec3d;
Vec3f unit_or_z(const Vec3d& v) {
    const double l = detail::norm(v);
    if (!(l > 0) || !std::isfinite(l)) return {0, 0, 1};
    return {float(v.x / l), float(v.y / l), float(v.z / l)};
}
Vec3d face_area_normal(const Mesh& m, std::size_t f) {
    const auto [a, b, c] = m.face(f);
    const Vec3d pa = detail::to_d(m.positions[a]);
    return cross(detail::to_d(m.positions[b]) - pa, detail::to_d(m.positions[c]) - pa);
}
}  // namespace

namespace {
// Area-weighted vertex normals, summed in place in the caller's storage (3 floats
// per vertex at `at(v)`, zeroed): a double accumulator beside it would be 24 bytes
// per vertex of fresh memory, 53 MB on a refined 1M-face mesh, for no visible gain
// (a vertex sums a handful of face normals).
// The face normals are scaled by 1 / (largest coordinate)^2 first, so that their
// float sums neither overflow nor lose precision at extreme coordinates.
template <class At>
void sum_vertex_normals(const Mesh& mesh, At at) {
    double extent = 0;
    for (const Vec3f& p : mesh.positions)
        extent = std::max(
            {extent, double(std::fabs(p.x)), double(std::fabs(p.y)), double(std::fabs(p.z))});
    const double scale = extent > 0 && std::isfinite(extent) ? 1.0 / (extent * extent) : 1.0;
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
        const Vec3d n = face_area_normal(mesh, f);
        for (int k = 0; k < 3; ++k) {
            float* a = at(mesh.indices[3 * f + k]);
            a[0] += float(scale * n.x);
            a[1] += float(scale * n.y);
            a[2] += float(scale * n.z);
        }
    }
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        float* a = at(v);
        const Vec3f u = unit_or_z({a[0], a[1], a[2]});
        a[0] = u.x;
        a[1] = u.y;
        a[2] = u.z;
    }
}
}  // namespace

std::vector<Vec3f> vertex_normals(const Mesh& mesh) {
    std::vector<float> n(3 * mesh.positions.size(), 0.0f);
    sum_vertex_normals(mesh, [&](std::size_t v) { return n.data() + 3 * v; });
    std::vector<Vec3f> out(mesh.positions.size());
    for (std::size_t v = 0; v < out.size(); ++v) out[v] = {n[3 * v], n[3 * v + 1], n[3 * v + 2]};
    return out;
}

void recompute_normals(Mesh& mesh, float crease_angle) {
    for (AttributeChannel& ch : mesh.attributes) {
        if (ch.kind != AttributeKind::Normal) continue;
        ch.components = 3;
        const std::size_t faces = mesh.face_count();
        if (ch.binding == Binding::PerVertex) {
            // In the channel's own storage (the refiner's output for it is as large).
            ch.values.clear();
            ch.values.shrink_to_fit();
            ch.values.reserve(3 * mesh.positions.size());
            detail::advise_huge_pages(ch.values);
            ch.values.assign(3 * mesh.positions.size(), 0.0f);
            sum_vertex_normals(mesh, [&](std::size_t v) { return ch.values.data() + 3 * v; });
        } else if (ch.binding == Binding::PerFace) {
            ch.values.resize(3 * faces);
            ch.indices.resize(faces);
            for (std::size_t f = 0; f < faces; ++f) {
                const Vec3f n = unit_or_z(face_area_normal(mesh, f));
                ch.values[3 * f] = n.x;
                ch.values[3 * f + 1] = n.y;
                ch.values[3 * f + 2] = n.z;
                ch.indices[f] = static_cast<std::uint32_t>(f);
            }
        } else {
            // Per corner: smooth over the faces around a vertex whose normals are within
            // crease_angle of this face's normal (VRML creaseAngle semantics).
            std::vector<Vec3f> fn(faces);
            std::vector<Vec3d> fa(faces);
            for (std::size_t f = 0; f < faces; ++f) {
                fa[f] = face_area_normal(mesh, f);
                fn[f] = unit_or_z(fa[f]);
            }
            const std::size_t nv = mesh.positions.size();
            std::vector<std::uint32_t> offset(nv + 1, 0), ring(3 * faces);
            for (const std::uint32_t v : mesh.indices) ++offset[v + 1];
            for (std::size_t v = 0; v < nv; ++v) offset[v + 1] += offset[v];
            std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
            for (std::size_t c = 0; c < 3 * faces; ++c)
                ring[fill[mesh.indices[c]]++] = static_cast<std::uint32_t>(c / 3);
            const double cos_limit = std::cos(double(crease_angle));
            ch.values.resize(9 * faces);
            ch.indices.resize(3 * faces);
            for (std::size_t c = 0; c < 3 * faces; ++c) {
                const std::size_t f = c / 3;
                const std::uint32_t v = mesh.indices[c];
                Vec3d sum{0, 0, 0};
                for (std::uint32_t k = offset[v]; k < offset[v + 1]; ++k) {
                    const std::uint32_t g = ring[k];
                    const double d = double(fn[f].x) * fn[g].x + double(fn[f].y) * fn[g].y +
                                     double(fn[f].z) * fn[g].z;
                    if (g == f || d >= cos_limit - 1e-12) {
                        sum.x += fa[g].x;
                        sum.y += fa[g].y;
                        sum.z += fa[g].z;
                    }
                }
                const Vec3f n = unit_or_z(sum);
                ch.values[3 * c] = n.x;
                ch.values[3 * c + 1] = n.y;
                ch.values[3 * c + 2] = n.z;
                ch.indices[c] = static_cast<std::uint32_t>(c);
            }
        }
    }
}

}  // namespace meshpost
