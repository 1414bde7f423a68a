#include "meshpost/scene.h"

#include "core/math.h"

namespace meshpost {
using detail::kIdentity4;
using detail::mul;
using detail::rotation_matrix;
using detail::scale_matrix;
using detail::translation_matrix;

bool Transform::is_identity() const noexcept {
    if (matrix) return *matrix == kIdentity4;
    return translation == std::array<double, 3>{0, 0, 0} &&
           rotation == std::array<double, 4>{0, 0, 0, 1} &&
           scale == std::array<double, 3>{1, 1, 1} && center == std::array<double, 3>{0, 0, 0};
}

std::array<double, 16> Transform::to_matrix() const noexcept {
    if (matrix) return *matrix;
    // T * C * R * SR * S * -SR * -C
    detail::Mat4 m = mul(translation_matrix(translation), translation_matrix(center));
    m = mul(m, rotation_matrix(rotation));
    m = mul(m, rotation_matrix(scale_orientation));
    m = mul(m, scale_matrix(scale));
    m = mul(m, rotation_matrix(scale_orientation, true));
    m = mul(m, translation_matrix(center, -1));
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
