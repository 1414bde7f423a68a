#include "meshpost/scene.h"

#include <cmath>

namespace meshpost {
namespace {
using M4 = std::array<double, 16>;  // column-major

M4 identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

M4 mul(const M4& a, const M4& b) {
    M4 r{};
    for (int c = 0; c < 4; ++c)
        for (int r_ = 0; r_ < 4; ++r_) {
            double s = 0;
            for (int k = 0; k < 4; ++k) s += a[k * 4 + r_] * b[c * 4 + k];
            r[c * 4 + r_] = s;
        }
    return r;
}

M4 translate(const std::array<double, 3>& t, double sign = 1) {
    M4 m = identity();
    m[12] = sign * t[0];
    m[13] = sign * t[1];
    m[14] = sign * t[2];
    return m;
}

M4 rotate(const std::array<double, 4>& q, bool inverse = false) {
    double x = q[0], y = q[1], z = q[2];
    const double w = q[3];
    if (inverse) x = -x, y = -y, z = -z;
    const double n = std::sqrt(x * x + y * y + z * z + w * w);
    if (n == 0) return identity();
    const double qx = x / n, qy = y / n, qz = z / n, qw = w / n;
    M4 m = identity();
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

M4 scale_matrix(const std::array<double, 3>& s) {
    M4 m = identity();
    m[0] = s[0];
    m[5] = s[1];
    m[10] = s[2];
    return m;
}
}  // namespace

bool Transform::is_identity() const noexcept {
    if (matrix) return *matrix == identity();
    return translation == std::array<double, 3>{0, 0, 0} &&
           rotation == std::array<double, 4>{0, 0, 0, 1} &&
           scale == std::array<double, 3>{1, 1, 1} && center == std::array<double, 3>{0, 0, 0};
}

std::array<double, 16> Transform::to_matrix() const noexcept {
    if (matrix) return *matrix;
    // T * C * R * SR * S * -SR * -C
    M4 m = mul(translate(translation), translate(center));
    m = mul(m, rotate(rotation));
    m = mul(m, rotate(scale_orientation));
    m = mul(m, scale_matrix(scale));
    m = mul(m, rotate(scale_orientation, true));
    m = mul(m, translate(center, -1));
    return m;
}

std::size_t Scene::face_count() const noexcept {
    std::size_t n = 0;
    for (const Shape& s : shapes)
        if (s.mode == PrimitiveMode::Triangles) n += s.mesh.face_count();
    return n;
}

std::size_t Scene::vertex_count() const noexcept {
    std::size_t n = 0;
    for (const Shape& s : shapes) n += s.mesh.vertex_count();
    return n;
}

Scene Scene::from_mesh(Mesh mesh, std::string name) {
    Scene scene;
    Shape shape;
    shape.name = name;
    shape.mesh = std::move(mesh);
    shape.source_node = "mesh";
    scene.shapes.push_back(std::move(shape));
    Node node;
    node.name = std::move(name);
    node.kind = "Transform";
    node.shapes.push_back(0);
    scene.nodes.push_back(std::move(node));
    scene.roots.push_back(0);
    return scene;
}

}  // namespace meshpost
