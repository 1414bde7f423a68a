// SPDX-License-Identifier: Apache-2.0
#include "helpers.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <utility>

namespace meshpost::test {
namespace {
void tri(Mesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    m.indices.insert(m.indices.end(), {a, b, c});
}
Vec3f normalize(Vec3f p) {
    const float l = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    return {p.x / l, p.y / l, p.z / l};
}
}  // namespace

Mesh tetrahedron() {
    Mesh m;
    m.positions = {{1, 1, 1}, {-1, -1, 1}, {-1, 1, -1}, {1, -1, -1}};
    tri(m, 0, 1, 3);
    tri(m, 0, 2, 1);
    tri(m, 0, 3, 2);
    tri(m, 1, 2, 3);
    return m;
}

Mesh octahedron() {
    Mesh m;
    m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    tri(m, 0, 2, 4);
    tri(m, 2, 1, 4);
    tri(m, 1, 3, 4);
    tri(m, 3, 0, 4);
    tri(m, 2, 0, 5);
    tri(m, 1, 2, 5);
    tri(m, 3, 1, 5);
    tri(m, 0, 3, 5);
    return m;
}

Mesh icosahedron() {
    Mesh m;
    const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
    m.positions = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
    for (auto& p : m.positions) p = normalize(p);
    const std::uint32_t f[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (auto& x : f) tri(m, x[0], x[1], x[2]);
    return m;
}

Mesh icosphere(int levels) {
    Mesh m = icosahedron();
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        auto get = [&](std::uint32_t a, std::uint32_t b) {
            auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            const Vec3f& p = m.positions[a];
            const Vec3f& q = m.positions[b];
            m.positions.push_back(normalize({(p.x + q.x) / 2, (p.y + q.y) / 2, (p.z + q.z) / 2}));
            const auto id = static_cast<std::uint32_t>(m.positions.size() - 1);
            mid.emplace(key, id);
            return id;
        };
        std::vector<std::uint32_t> out;
        for (std::size_t f = 0; f < m.face_count(); ++f) {
            const auto [a, b, c] = m.face(f);
            const auto ab = get(a, b), bc = get(b, c), ca = get(c, a);
            out.insert(out.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
        }
        m.indices = std::move(out);
    }
    return m;
}

Mesh torus(int mm, int n, float big_r, float r) {
    Mesh m;
    for (int i = 0; i < mm; ++i)
        for (int j = 0; j < n; ++j) {
            const float u = 2 * float(M_PI) * i / mm, v = 2 * float(M_PI) * j / n;
            m.positions.push_back({(big_r + r * std::cos(v)) * std::cos(u),
                                   (big_r + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
        }
    auto id = [&](int i, int j) { return std::uint32_t(((i + mm) % mm) * n + (j + n) % n); };
    for (int i = 0; i < mm; ++i)
        for (int j = 0; j < n; ++j) {
            tri(m, id(i, j), id(i + 1, j), id(i + 1, j + 1));
            tri(m, id(i, j), id(i + 1, j + 1), id(i, j + 1));
        }
    return m;
}

Mesh cube() {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                   {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    const std::uint32_t q[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                   {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
    for (auto& f : q) {
        tri(m, f[0], f[1], f[2]);
        tri(m, f[0], f[2], f[3]);
    }
    return m;
}

Mesh open_cylinder(int segments, int rings) {
    Mesh m;
    for (int i = 0; i <= rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const float a = 2 * float(M_PI) * j / segments;
            m.positions.push_back({std::cos(a), std::sin(a), float(i) / rings});
        }
    auto id = [&](int i, int j) { return std::uint32_t(i * segments + (j + segments) % segments); };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            tri(m, id(i, j), id(i, j + 1), id(i + 1, j + 1));
            tri(m, id(i, j), id(i + 1, j + 1), id(i + 1, j));
        }
    return m;
}

Mesh grid(int n) {
    Mesh m;
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) m.positions.push_back({float(j) / n, float(i) / n, 0});
    auto id = [&](int i, int j) { return std::uint32_t(i * (n + 1) + j); };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            tri(m, id(i, j), id(i, j + 1), id(i + 1, j + 1));
            tri(m, id(i, j), id(i + 1, j + 1), id(i + 1, j));
        }
    return m;
}

Mesh folded_grid(int n) {
    Mesh m = grid(n);
    for (auto& p : m.positions) {
        const float x = p.x - 0.5f;
        if (x > 0) p = {0.5f, p.y, x};  // the right half turns up by 90°
    }
    return m;
}

Mesh bipyramid(int k) {
    Mesh m;
    for (int j = 0; j < k; ++j) {
        const float a = 2 * float(M_PI) * j / k;
        m.positions.push_back({std::cos(a), std::sin(a), 0});
    }
    m.positions.push_back({0, 0, 1});
    m.positions.push_back({0, 0, -1});
    const auto top = std::uint32_t(k), bottom = std::uint32_t(k + 1);
    for (int j = 0; j < k; ++j) {
        const auto a = std::uint32_t(j), b = std::uint32_t((j + 1) % k);
        tri(m, a, b, top);
        tri(m, b, a, bottom);
    }
    return m;
}

Mesh bumpy_sphere(int levels, unsigned seed) {
    Mesh m = icosphere(levels);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> d(0.85f, 1.15f);
    for (auto& p : m.positions) {
        const float s = d(rng);
        p = {p.x * s, p.y * s, p.z * s};
    }
    return m;
}

std::array<double, 3> face_normal(const Mesh& m, std::size_t f) {
    const auto t = m.face(f);
    const Vec3f &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
    const double vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
    return {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
}

std::array<double, 3> unit_face_normal(const Mesh& m, std::size_t f) {
    std::array<double, 3> n = face_normal(m, f);
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& x : n) x /= l;
    return n;
}

RefineOptions refine_options(int levels, bool uniform) {
    RefineOptions o;
    o.levels = levels;
    o.uniform = uniform;
    return o;
}

double signed_volume(const Mesh& m) {
    double v = 0;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto [a, b, c] = m.face(f);
        const Vec3f &p = m.positions[a], &q = m.positions[b], &r = m.positions[c];
        v += double(p.x) * (double(q.y) * r.z - double(q.z) * r.y) -
             double(p.y) * (double(q.x) * r.z - double(q.z) * r.x) +
             double(p.z) * (double(q.x) * r.y - double(q.y) * r.x);
    }
    return v / 6;
}

namespace {
std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed_edges(const Mesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> e;
    for (std::size_t f = 0; f < m.face_count(); ++f)
        for (int k = 0; k < 3; ++k) ++e[{m.indices[3 * f + k], m.indices[3 * f + (k + 1) % 3]}];
    return e;
}
}  // namespace

long euler_characteristic(const Mesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> und;
    for (const auto& [k, n] : directed_edges(m)) und[std::minmax(k.first, k.second)] += n;
    std::vector<bool> used(m.vertex_count());
    for (auto i : m.indices) used[i] = true;
    const long v = std::count(used.begin(), used.end(), true);
    return v - long(und.size()) + long(m.face_count());
}

std::size_t count_boundary_edges(const Mesh& m) {
    const auto d = directed_edges(m);
    std::size_t n = 0;
    for (const auto& [k, c] : d)
        if (c == 1 && !d.count({k.second, k.first})) ++n;
    return n;
}

std::size_t count_bad_edges(const Mesh& m) {
    const auto d = directed_edges(m);
    std::size_t n = 0;
    for (const auto& [k, c] : d) {
        auto it = d.find({k.second, k.first});
        if (c > 1 || (it != d.end() && it->second != 1)) ++n;
    }
    return n;
}

std::filesystem::path shared_model(const std::string& rel) {
    const std::filesystem::path p = std::filesystem::path(MESHPOST_SHARED_MODELS_DIR) / rel;
    return std::filesystem::exists(p) ? p : std::filesystem::path{};
}

}  // namespace meshpost::test
