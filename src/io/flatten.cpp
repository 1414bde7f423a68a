// Scene -> one mesh for the single-mesh writers.
#include "io/flatten.h"

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace meshpost::detail {
namespace {

using M4 = std::array<double, 16>;  // column-major

M4 mul(const M4& a, const M4& b) {
    M4 r{};
    for (int c = 0; c < 4; ++c)
        for (int row = 0; row < 4; ++row) {
            double s = 0;
            for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[c * 4 + k];
            r[c * 4 + row] = s;
        }
    return r;
}

constexpr M4 kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

struct Instance {
    std::uint32_t shape;
    M4 matrix;
};

Status collect(const Scene& scene, std::uint32_t node, const M4& parent, std::vector<bool>& on_path,
               std::size_t depth, std::vector<Instance>& out) {
    if (node >= scene.nodes.size())
        return make_error(ErrorCode::InvalidMesh,
                          "node index " + std::to_string(node) + " is past the " +
                              std::to_string(scene.nodes.size()) + " nodes");
    if (on_path[node] || depth > 1024)
        return make_error(ErrorCode::InvalidMesh,
                          "node " + std::to_string(node) + " is its own ancestor (cycle)");
    const Node& n = scene.nodes[node];
    const M4 m = mul(parent, n.transform.to_matrix());
    for (const std::uint32_t s : n.shapes) {
        if (s >= scene.shapes.size())
            return make_error(ErrorCode::InvalidMesh,
                              "node " + std::to_string(node) + " uses shape " + std::to_string(s) +
                                  " past the " + std::to_string(scene.shapes.size()));
        out.push_back({s, m});
    }
    on_path[node] = true;
    for (const std::uint32_t c : n.children)
        MESHPOST_TRY(collect(scene, c, m, on_path, depth + 1, out));
    on_path[node] = false;
    return Ok{};
}

Vec3f apply_point(const M4& m, const Vec3f& p) {
    return {static_cast<float>(m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12]),
            static_cast<float>(m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13]),
            static_cast<float>(m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14])};
}

// Cofactor matrix of the upper 3x3 (= inverse transpose times determinant).
std::array<double, 9> normal_matrix(const M4& m) {
    auto a = [&](int r, int c) { return m[c * 4 + r]; };
    std::array<double, 9> n{};  // row-major
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            const int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
            n[r * 3 + c] = a(r1, c1) * a(r2, c2) - a(r1, c2) * a(r2, c1);
        }
    return n;
}

bool is_identity(const M4& m) { return m == kIdentity; }

std::uint64_t sat_add(std::uint64_t a, std::uint64_t b) {
    const std::uint64_t cap = std::uint64_t{1} << 62;
    return a >= cap || b >= cap || a + b >= cap ? cap : a + b;
}

}  // namespace

InstanceCount count_instances(const Scene& scene) {
    // Post-order over the DAG with an explicit stack (memoised per node).
    const std::size_t n = scene.nodes.size();
    std::vector<InstanceCount> memo(n);
    std::vector<std::uint8_t> state(n, 0);  // 0 new, 1 on the stack, 2 done
    std::vector<std::pair<std::uint32_t, std::size_t>> stack;
    auto visit = [&](std::uint32_t root) {
        if (root >= n || state[root] != 0) return;
        stack.push_back({root, 0});
        state[root] = 1;
        while (!stack.empty()) {
            auto& [node, next] = stack.back();
            const Node& nd = scene.nodes[node];
            if (next < nd.children.size()) {
                const std::uint32_t c = nd.children[next++];
                if (c < n && state[c] == 0) {
                    state[c] = 1;
                    stack.push_back({c, 0});
                }
                continue;
            }
            InstanceCount ic{1, 0};
            for (const std::uint32_t s : nd.shapes)
                if (s < scene.shapes.size() && scene.shapes[s].mode == PrimitiveMode::Triangles)
                    ic.faces = sat_add(ic.faces, scene.shapes[s].mesh.face_count());
            for (const std::uint32_t c : nd.children)
                if (c < n && state[c] == 2) {  // a child still on the stack is a cycle
                    ic.nodes = sat_add(ic.nodes, memo[c].nodes);
                    ic.faces = sat_add(ic.faces, memo[c].faces);
                }
            memo[node] = ic;
            state[node] = 2;
            stack.pop_back();
        }
    };
    InstanceCount total;
    for (const std::uint32_t r : scene.roots) {
        visit(r);
        if (r < n) {
            total.nodes = sat_add(total.nodes, memo[r].nodes);
            total.faces = sat_add(total.faces, memo[r].faces);
        }
    }
    return total;
}

Result<Mesh> flatten_scene(const Scene& scene, const std::string& format_name,
                           Diagnostics& diagnostics) {
    auto loss = [&](std::string msg) {
        diagnostics.push_back(
            Diagnostic{Diagnostic::Kind::Loss, format_name + " output: " + std::move(msg), {}});
    };
    const InstanceCount count = count_instances(scene);
    if (count.nodes > kMaxUnsharedNodes || count.faces > kMaxFlattenedFaces)
        return make_error(ErrorCode::LimitExceeded,
                          format_name + " output holds one mesh, but flattening the scene's " +
                              "shared (DEF/USE) nodes would make " + std::to_string(count.nodes) +
                              " node instances and " + std::to_string(count.faces) +
                              " faces (limits " + std::to_string(kMaxUnsharedNodes) + " and " +
                              std::to_string(kMaxFlattenedFaces) +
                              "); write VRML or X3D, which keep the sharing");
    std::vector<Instance> instances;
    if (scene.nodes.empty()) {
        for (std::uint32_t s = 0; s < scene.shapes.size(); ++s) instances.push_back({s, kIdentity});
    } else {
        std::vector<bool> on_path(scene.nodes.size(), false);
        for (const std::uint32_t r : scene.roots)
            MESHPOST_TRY(collect(scene, r, kIdentity, on_path, 0, instances));
    }
    std::vector<Instance> tris;
    std::size_t skipped = 0;
    for (const Instance& i : instances) {
        if (scene.shapes[i.shape].mode == PrimitiveMode::Triangles)
            tris.push_back(i);
        else
            ++skipped;
    }
    if (skipped > 0)
        loss(std::to_string(skipped) +
             " point/line shape instance(s) are not written (only triangles)");
    if (!scene.materials.empty() || !scene.textures.empty())
        loss("materials (" + std::to_string(scene.materials.size()) + ") and textures (" +
             std::to_string(scene.textures.size()) + ") are not written");
    if (tris.empty()) return Mesh{};
    if (tris.size() == 1 && is_identity(tris[0].matrix)) return scene.shapes[tris[0].shape].mesh;
    if (tris.size() > 1)
        loss("scene structure flattened: " + std::to_string(tris.size()) +
             " shape instances merged into one mesh with transforms applied");

    // Channels every merged shape has, with the same components and kind.
    const Mesh& first = scene.shapes[tris[0].shape].mesh;
    std::vector<const AttributeChannel*> keep;
    for (const AttributeChannel& ch : first.attributes) {
        bool all = true;
        for (const Instance& i : tris) {
            const AttributeChannel* o = scene.shapes[i.shape].mesh.find(std::string_view(ch.name));
            all = all && o && o->components == ch.components && o->kind == ch.kind;
        }
        if (all)
            keep.push_back(&ch);
        else
            loss("attribute " + ch.name + " is not in every merged shape and is dropped");
    }
    Mesh out;
    for (const AttributeChannel* ch : keep) {
        AttributeChannel c;
        c.name = ch->name;
        c.kind = ch->kind;
        c.components = ch->components;
        c.binding = Binding::PerCorner;
        out.attributes.push_back(std::move(c));
    }
    for (const Instance& inst : tris) {
        const Mesh& m = scene.shapes[inst.shape].mesh;
        MESHPOST_TRY(validate(m));
        const auto base = static_cast<std::uint32_t>(out.positions.size());
        for (const Vec3f& p : m.positions) out.positions.push_back(apply_point(inst.matrix, p));
        for (const std::uint32_t i : m.indices) out.indices.push_back(base + i);
        const auto nm = normal_matrix(inst.matrix);
        for (std::size_t k = 0; k < keep.size(); ++k) {
            const AttributeChannel& src = *m.find(std::string_view(keep[k]->name));
            AttributeChannel& dst = out.attributes[k];
            const auto vbase = static_cast<std::uint32_t>(dst.value_count());
            const std::size_t first_value = dst.values.size();
            dst.values.insert(dst.values.end(), src.values.begin(), src.values.end());
            if (src.kind == AttributeKind::Normal && src.components == 3 &&
                !is_identity(inst.matrix)) {
                for (std::size_t v = first_value; v + 2 < dst.values.size(); v += 3) {
                    const double x = dst.values[v], y = dst.values[v + 1], z = dst.values[v + 2];
                    double n[3];
                    for (int r = 0; r < 3; ++r)
                        n[r] = nm[r * 3] * x + nm[r * 3 + 1] * y + nm[r * 3 + 2] * z;
                    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                    if (len > 0)
                        for (int r = 0; r < 3; ++r)
                            dst.values[v + r] = static_cast<float>(n[r] / len);
                }
            }
            for (std::size_t c = 0; c < m.indices.size(); ++c) {
                std::uint32_t idx = 0;
                switch (src.binding) {
                    case Binding::PerVertex:
                        idx = m.indices[c];
                        break;
                    case Binding::PerFace:
                        idx = src.indices[c / 3];
                        break;
                    case Binding::PerCorner:
                        idx = src.indices[c];
                        break;
                }
                dst.indices.push_back(vbase + idx);
            }
        }
    }
    return out;
}

}  // namespace meshpost::detail
