// SPDX-License-Identifier: Apache-2.0
// Tangent regeneration (Lengyel 2001). See tangents.h.
#include "refine/tangents.h"

#include <cmath>
#include <vector>

#include "core/channel.h"
#include "core/math.h"

namespace meshpost::detail {
namespace {

Vec3d value3(const AttributeChannel& ch, std::uint32_t i) {
    const float* v = ch.values.data() + std::size_t(i) * ch.components;
    return {v[0], ch.components > 1 ? v[1] : 0.0, ch.components > 2 ? v[2] : 0.0};
}

// Any unit vector orthogonal to n.
Vec3d orthogonal(Vec3d n) {
    const Vec3d axis = std::fabs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
    const Vec3d t = axis - dot(axis, n) * n;
    return (1.0 / norm(t)) * t;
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
    std::vector<Vec3d> corner_normal(corners);
    if (normal) {
        for (std::size_t c = 0; c < corners; ++c)
            corner_normal[c] = value3(*normal, value_index(mesh, *normal, c));
    } else {
        const std::vector<Vec3f> vn = vertex_normals(mesh);
        for (std::size_t c = 0; c < corners; ++c) corner_normal[c] = to_d(vn[mesh.indices[c]]);
    }
    // Triangle tangents and bitangents, area weighted (Lengyel's sdir/tdir times
    // the UV-space area sign are the raw dP/du and dP/dv scaled by the 3D area).
    const std::size_t faces = mesh.face_count();
    std::vector<Vec3d> face_t(faces), face_b(faces);
    for (std::size_t f = 0; f < faces; ++f) {
        const Vec3d p0 = to_d(mesh.positions[mesh.indices[3 * f]]);
        const Vec3d e1 = to_d(mesh.positions[mesh.indices[3 * f + 1]]) - p0;
        const Vec3d e2 = to_d(mesh.positions[mesh.indices[3 * f + 2]]) - p0;
        const Vec3d w0 = value3(*uv, value_index(mesh, *uv, 3 * f));
        const Vec3d d1 = value3(*uv, value_index(mesh, *uv, 3 * f + 1)) - w0;
        const Vec3d d2 = value3(*uv, value_index(mesh, *uv, 3 * f + 2)) - w0;
        const double det = d1.x * d2.y - d2.x * d1.y;
        if (!(std::fabs(det) > 1e-20) || !std::isfinite(det)) continue;
        const double r = 1.0 / det;
        const Vec3d t = r * (d2.y * e1 - d1.y * e2);  // dP/du
        const Vec3d b = r * (d1.x * e2 - d2.x * e1);  // dP/dv
        // Weight by the triangle's 3D area so that large faces dominate.
        const double area = 0.5 * norm(cross(e1, e2));
        const double lt = norm(t), lb = norm(b);
        if (lt > 0) face_t[f] = (area / lt) * t;
        if (lb > 0) face_b[f] = (area / lb) * b;
    }
    for (AttributeChannel& ch : mesh.attributes) {
        if (ch.kind != AttributeKind::Tangent || ch.components < 3) continue;
        const std::size_t n = ch.value_count();
        std::vector<Vec3d> sum_t(n), sum_b(n), sum_n(n);
        for (std::size_t c = 0; c < corners; ++c) {
            const std::uint32_t i = value_index(mesh, ch, c);
            sum_t[i] = sum_t[i] + face_t[c / 3];
            sum_b[i] = sum_b[i] + face_b[c / 3];
            sum_n[i] = sum_n[i] + corner_normal[c];
        }
        for (std::size_t i = 0; i < n; ++i) {
            float* out = ch.values.data() + i * ch.components;
            const double ln = norm(sum_n[i]);
            const Vec3d nrm = ln > 0 && std::isfinite(ln) ? (1.0 / ln) * sum_n[i] : Vec3d{0, 0, 1};
            Vec3d t = sum_t[i] - dot(sum_t[i], nrm) * nrm;
            double lt = norm(t);
            if (!(lt > 1e-12 * (1 + norm(sum_t[i])))) {
                // No usable triangle: keep the interpolated direction if it has one.
                const Vec3d old{out[0], out[1], out[2]};
                t = old - dot(old, nrm) * nrm;
                lt = norm(t);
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
