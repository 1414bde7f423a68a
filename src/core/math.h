// SPDX-License-Identifier: Apache-2.0
// Internal: the one home of meshpost's small linear algebra (issue 23, review §2.3).
// Vec3d for double-precision geometry (accumulate in double, store float: STYLE
// §4.4.9), Mat4 for node transforms (column-major, as Transform::to_matrix and glTF),
// and the quaternion <-> axis-angle conversions of VRML/X3D SFRotation.
// Header-only and std-only (<array>, <cmath>), so it is cheap to include anywhere.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "meshpost/mesh.h"

namespace meshpost::detail {

// ---- Vec3d -------------------------------------------------------------------

struct Vec3d {
    double x = 0, y = 0, z = 0;
};

inline constexpr Vec3d operator+(Vec3d a, Vec3d b) noexcept {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline constexpr Vec3d operator-(Vec3d a, Vec3d b) noexcept {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline constexpr Vec3d operator-(Vec3d a) noexcept { return {-a.x, -a.y, -a.z}; }
inline constexpr Vec3d operator*(Vec3d a, double s) noexcept { return {a.x * s, a.y * s, a.z * s}; }
inline constexpr Vec3d operator*(double s, Vec3d a) noexcept { return {a.x * s, a.y * s, a.z * s}; }
inline constexpr Vec3d& operator+=(Vec3d& a, Vec3d b) noexcept {
    a.x += b.x, a.y += b.y, a.z += b.z;
    return a;
}
inline constexpr double dot(Vec3d a, Vec3d b) noexcept { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline constexpr Vec3d cross(Vec3d a, Vec3d b) noexcept {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3d a) noexcept { return std::sqrt(dot(a, a)); }
/// a / |a|, or the zero vector when |a| is 0 or not finite.
inline Vec3d normalized(Vec3d a) noexcept {
    const double l = norm(a);
    return l > 0 && std::isfinite(l) ? a * (1.0 / l) : Vec3d{};
}
inline constexpr Vec3d to_d(Vec3f p) noexcept { return {p.x, p.y, p.z}; }
inline constexpr Vec3f to_f(Vec3d p) noexcept {
    return {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
}
/// a - b of two stored points, in double (each float widened first: exact inputs,
/// one rounding per component). Equal to to_d(a) - to_d(b).
inline constexpr Vec3d sub(Vec3f a, Vec3f b) noexcept {
    return {double(a.x) - b.x, double(a.y) - b.y, double(a.z) - b.z};
}

// ---- Mat4 (column-major: element (row r, column c) is m[c * 4 + r]) ------------

using Mat4 = std::array<double, 16>;

inline constexpr Mat4 kIdentity4{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

/// a * b (b applied first).
inline constexpr Mat4 mul(const Mat4& a, const Mat4& b) noexcept {
    Mat4 r{};
    for (int c = 0; c < 4; ++c)
        for (int row = 0; row < 4; ++row) {
            double s = 0;
            for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[c * 4 + k];
            r[c * 4 + row] = s;
        }
    return r;
}

inline constexpr Mat4 translation_matrix(const std::array<double, 3>& t, double sign = 1) noexcept {
    Mat4 m = kIdentity4;
    m[12] = sign * t[0];
    m[13] = sign * t[1];
    m[14] = sign * t[2];
    return m;
}

inline constexpr Mat4 scale_matrix(const std::array<double, 3>& s) noexcept {
    Mat4 m = kIdentity4;
    m[0] = s[0];
    m[5] = s[1];
    m[10] = s[2];
    return m;
}

/// The rotation of quaternion q = (x, y, z, w), normalised first; its inverse when
/// `inverse`. The zero quaternion gives the identity.
inline Mat4 rotation_matrix(const std::array<double, 4>& q, bool inverse = false) noexcept {
    double x = q[0], y = q[1], z = q[2];
    const double w = q[3];
    if (inverse) x = -x, y = -y, z = -z;
    const double n = std::sqrt(x * x + y * y + z * z + w * w);
    if (n == 0) return kIdentity4;
    const double qx = x / n, qy = y / n, qz = z / n, qw = w / n;
    Mat4 m = kIdentity4;
    m[0] = 1 - 2 * (qy * qy + qz * qz);
    m[1] = 2 * (qx * qy + qz * qw);
    m[2] = 2 * (qx * qz - qy * qw);
    m[4] = 2 * (qx * qy - qz * qw);
    m[5] = 1 - 2 * (qx * qx + qz * qz);
    m[6] = 2 * (qy * qz + qx * qw);
    m[8] = 2 * (qx * qz + qy * qw);
    m[9] = 2 * (qy * qz - qx * qw);
    m[10] = 1 - 2 * (qx * qx + qy * qy);
    return m;
}

/// Determinant of the upper 3x3 (< 0: the transform mirrors, and turns faces inside out).
inline constexpr double det3(const Mat4& t) noexcept {
    return t[0] * (t[5] * t[10] - t[9] * t[6]) - t[4] * (t[1] * t[10] - t[9] * t[2]) +
           t[8] * (t[1] * t[6] - t[5] * t[2]);
}

/// m * (p, 1), affine: the bottom row is ignored (glTF node matrices must be affine,
/// and VRML/X3D transforms always are).
inline constexpr Vec3d apply_point(const Mat4& m, Vec3d p) noexcept {
    return {m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12],
            m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
            m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]};
}

/// The cofactor matrix of the upper 3x3 (the inverse transpose times the
/// determinant), row-major: what normals are multiplied by. Defined for singular
/// matrices too; renormalise the result.
using Mat3 = std::array<double, 9>;
inline constexpr Mat3 normal_matrix(const Mat4& m) noexcept {
    Mat3 n{};
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            const int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
            n[r * 3 + c] = m[c1 * 4 + r1] * m[c2 * 4 + r2] - m[c2 * 4 + r1] * m[c1 * 4 + r2];
        }
    return n;
}

/// normal_matrix(m) * v, not renormalised.
inline constexpr Vec3d apply_normal(const Mat3& n, Vec3d v) noexcept {
    return {n[0] * v.x + n[1] * v.y + n[2] * v.z, n[3] * v.x + n[4] * v.y + n[5] * v.z,
            n[6] * v.x + n[7] * v.y + n[8] * v.z};
}

// ---- quaternions (x, y, z, w) ------------------------------------------------

/// An SFRotation (axis x, y, z, angle) as a unit quaternion; the identity for a
/// zero axis or angle.
inline std::array<double, 4> axis_angle_to_quaternion(const std::array<double, 4>& r) noexcept {
    const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    if (len == 0 || r[3] == 0) return {0, 0, 0, 1};
    const double s = std::sin(r[3] / 2) / len;
    return {r[0] * s, r[1] * s, r[2] * s, std::cos(r[3] / 2)};
}

/// A quaternion (normalised first) as an SFRotation with its angle in [0, pi];
/// (0 0 1 0) for the identity or the zero quaternion.
inline std::array<double, 4> quaternion_to_axis_angle(const std::array<double, 4>& q) noexcept {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (n == 0) return {0, 0, 1, 0};
    double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
    if (w < 0) x = -x, y = -y, z = -z, w = -w;
    const double s = std::sqrt(std::max(0.0, 1 - w * w));
    if (s < 1e-15) return {0, 0, 1, 0};
    return {x / s, y / s, z / s, 2 * std::acos(std::min(1.0, w))};
}

}  // namespace meshpost::detail
