// SPDX-License-Identifier: Apache-2.0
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

namespace {
struct KindName {
    NodeKind kind;
    std::string_view name;
};
constexpr KindName kKindNames[] = {
    {NodeKind::Transform, "Transform"}, {NodeKind::Group, "Group"},
    {NodeKind::Switch, "Switch"},       {NodeKind::LOD, "LOD"},
    {NodeKind::Anchor, "Anchor"},       {NodeKind::Billboard, "Billboard"},
    {NodeKind::Collision, "Collision"}, {NodeKind::StaticGroup, "StaticGroup"},
    {NodeKind::Shape, "Shape"},
};
// Statements of the classic encoding, then the XML encoding's statement elements.
constexpr std::string_view kStatements[] = {
    "ROUTE",  "PROTO",        "EXTERNPROTO",        "IMPORT",
    "EXPORT", "PROFILE",      "COMPONENT",          "META",
    "UNIT",   "ProtoDeclare", "ExternProtoDeclare", "component",
    "meta",   "unit"};
}  // namespace

std::string_view type_name(const Node& node) noexcept {
    for (const KindName& k : kKindNames)
        if (k.kind == node.kind) return k.name;
    return node.type;
}

void set_type(Node& node, std::string_view type) {
    node.type.clear();
    for (const KindName& k : kKindNames)
        if (k.name == type) {
            node.kind = k.kind;
            return;
        }
    node.kind = NodeKind::Passthrough;
    for (const std::string_view s : kStatements)
        if (s == type) node.kind = NodeKind::Statement;
    node.type = std::string(type);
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
    node.kind = NodeKind::Transform;
    node.shapes.push_back(0);
    scene.nodes.push_back(std::move(node));
    scene.roots.push_back(0);
    return scene;
}

}  // namespace meshpost
