// SPDX-License-Identifier: Apache-2.0
// Tangent regeneration (Lengyel 2001). See tangents.h.
#include "refine/tangents.h"

#include <cmath>
#include <vector>

namespace meshpost::detail {
namespace {

struct V3 {
    double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
V3 to_v3(const Vec3f& p) { return {p.x, p.y, p.z}; }

// Index of the value used at corner c (= 3f + k) of a channel.
std::uint32_t value_at(const Mesh& m, const AttributeChannel& ch, std::size_t c) {
    switch (ch.binding) {
        case Binding::PerVertex:
            return m.indices[c];
        case Binding::PerFace:
            return ch.indices[c / 3];
        case Binding::PerCorner:
            break;
    }
    return ch.indices[c];
}

V3 value3(const AttributeChannel& ch, std::uint32_t i) {
    const float* v = ch.values.data() + std::size_t(i) * ch.components;
    return {v[0], ch.components > 1 ? v[1] : 0.0, ch.components > 2 ? v[2] : 0.0};
}

// Any unit vector orthogonal to n.
V3 orthogonal(V3 n) {
    const V3 axis = std::fabs(n.x) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
    const V3 t = axis - dot(axis, n) * n;
    return (1.0 / std::sqrt(dot(t, t))) * t;
}

}  // namespace

bool regenerate_tangents(Mesh& mesh) {
    const AttributeChannel* uv = nullptr;
    const AttributeChannel* normal = nullptr;
    for (const AttributeChannel& ch : mesh.attributes) {
        if (!uv && ch.kind == AttributeKind::TexCoord && ch.components == 2) uv = &ch;
        if (!normal && ch.kind == AttributeKind::Normal && ch.components == 3) normal = &ch;
    }
    if (!uv) return false;
    const std::size_t corners = mesh.indices.size();
    // Normal at every corner.
    std::vector<V3> corner_normal(corners);
    if (normal) {
        for (std::size_t c = 0; c < corners; ++c)
            corner_normal[c] = value3(*normal, value_at(mesh, *normal, c));
    } else {
        const std::vector<Vec3f> vn = vertex_normals(mesh);
        for (std::size_t c = 0; c < corners; ++c) corner_normal[c] = to_v3(vn[mesh.indices[c]]);
    }
    // Triangle tangents and bitangents, area weighted (Lengyel's sdir/tdir times
    // the UV-space area sign are the raw dP/du and dP/dv scaled by the 3D area).
    const std::size_t faces = mesh.face_count();
    std::vector<V3> face_t(faces), face_b(faces);
    for (std::size_t f = 0; f < faces; ++f) {
        const V3 p0 = to_v3(mesh.positions[mesh.indices[3 * f]]);
        const V3 e1 = to_v3(mesh.positions[mesh.indices[3 * f + 1]]) - p0;
        const V3 e2 = to_v3(mesh.positions[mesh.indices[3 * f + 2]]) - p0;
        const V3 w0 = value3(*uv, value_at(mesh, *uv, 3 * f));
        const V3 d1 = value3(*uv, value_at(mesh, *uv, 3 * f + 1)) - w0;
        const V3 d2 = value3(*uv, value_at(mesh, *uv, 3 * f + 2)) - w0;
        const double det = d1.x * d2.y - d2.x * d1.y;
        if (!(std::fabs(det) > 1e-20) || !std::isfinite(det)) continue;
        const double r = 1.0 / det;
        const V3 t = r * (d2.y * e1 - d1.y * e2);  // dP/du
        const V3 b = r * (d1.x * e2 - d2.x * e1);  // dP/dv
        // Weight by the triangle's 3D area so that large faces dominate.
        const double area = 0.5 * std::sqrt(dot(cross(e1, e2), cross(e1, e2)));
        const double lt = std::sqrt(dot(t, t)), lb = std::sqrt(dot(b, b));
        if (lt > 0) face_t[f] = (area / lt) * t;
        if (lb > 0) face_b[f] = (area / lb) * b;
    }
    for (AttributeChannel& ch : mesh.attributes) {
        if (ch.kind != AttributeKind::Tangent || ch.components < 3) continue;
        const std::size_t n = ch.value_count();
        std::vector<V3> sum_t(n), sum_b(n), sum_n(n);
        for (std::size_t c = 0; c < corners; ++c) {
            const std::uint32_t i = value_at(mesh, ch, c);
            sum_t[i] = sum_t[i] + face_t[c / 3];
            sum_b[i] = sum_b[i] + face_b[c / 3];
            sum_n[i] = sum_n[i] + corner_normal[c];
        }
        for (std::size_t i = 0; i < n; ++i) {
            float* out = ch.values.data() + i * ch.components;
            const double ln = std::sqrt(dot(sum_n[i], sum_n[i]));
            const V3 nrm = ln > 0 && std::isfinite(ln) ? (1.0 / ln) * sum_n[i] : V3{0, 0, 1};
            V3 t = sum_t[i] - dot(sum_t[i], nrm) * nrm;
            double lt = std::sqrt(dot(t, t));
            if (!(lt > 1e-12 * (1 + std::sqrt(dot(sum_t[i], sum_t[i]))))) {
                // No usable triangle: keep the interpolated direction if it has one.
                const V3 old{out[0], out[1], out[2]};
                t = old - dot(old, nrm) * nrm;
                lt = std::sqrt(dot(t, t));
                if (!(lt > 1e-6)) t = orthogonal(nrm), lt = 1;
            }
            t = (1.0 / lt) * t;
            out[0] = float(t.x);
            out[1] = float(t.y);
            out[2] = float(t.z);
            if (ch.components == 4) {
                const double hand = dot(cross(nrm, t), sum_b[i]);
                out[3] = hand < 0 ? -1.0f : hand > 0 ? 1.0f : (out[3] < 0 ? -1.0f : 1.0f);
            }
        }
    }
    return true;
}

}  // namespace meshpost::detail
