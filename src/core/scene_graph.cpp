// SPDX-License-Identifier: Apache-2.0
// The scene graph's walks, iterative (explicit stacks), each in one place. See scene_graph.h.
#include "core/scene_graph.h"

#include <string>
#include <utility>

namespace meshpost::detail {
namespace {

std::string num(std::size_t v) { return std::to_string(v); }

std::uint64_t sat_add(std::uint64_t a, std::uint64_t b) {
    const std::uint64_t cap = std::uint64_t{1} << 62;
    return a >= cap || b >= cap || a + b >= cap ? cap : a + b;
}

// Nodes reachable from the roots (each once; indices out of range skipped).
std::vector<bool> reachable_nodes(const Scene& scene) {
    const std::size_t n = scene.nodes.size();
    std::vector<bool> seen(n, false);
    std::vector<std::uint32_t> stack;
    for (const std::uint32_t r : scene.roots)
        if (r < n && !seen[r]) seen[r] = true, stack.push_back(r);
    while (!stack.empty()) {
        const std::uint32_t node = stack.back();
        stack.pop_back();
        for (const std::uint32_t c : scene.nodes[node].children)
            if (c < n && !seen[c]) seen[c] = true, stack.push_back(c);
    }
    return seen;
}

}  // namespace

Status check_graph(const Scene& scene) {
    const std::size_t n = scene.nodes.size();
    for (const std::uint32_t r : scene.roots)
        if (r >= n)
            return make_error(ErrorCode::InvalidMesh,
                              "root node " + num(r) + " is past the " + num(n) + " nodes");
    for (std::size_t i = 0; i < n; ++i) {
        for (const std::uint32_t c : scene.nodes[i].children)
            if (c >= n)
                return make_error(
                    ErrorCode::InvalidMesh,
                    "node " + num(i) + " has child " + num(c) + " past the " + num(n) + " nodes");
        for (const std::uint32_t s : scene.nodes[i].shapes)
            if (s >= scene.shapes.size())
                return make_error(ErrorCode::InvalidMesh, "node " + num(i) + " uses shape " +
                                                              num(s) + " past the " +
                                                              num(scene.shapes.size()) + " shapes");
    }
    // Cycles: depth first from every node, 0 new, 1 on the path, 2 done.
    std::vector<std::uint8_t> state(n, 0);
    std::vector<std::pair<std::uint32_t, std::size_t>> stack;
    for (std::uint32_t start = 0; start < n; ++start) {
        if (state[start] != 0) continue;
        state[start] = 1;
        stack.push_back({start, 0});
        while (!stack.empty()) {
            auto& [node, next] = stack.back();
            const std::vector<std::uint32_t>& children = scene.nodes[node].children;
            if (next == children.size()) {
                state[node] = 2;
                stack.pop_back();
                continue;
            }
            const std::uint32_t c = children[next++];
            if (state[c] == 1)
                return make_error(ErrorCode::InvalidMesh,
                                  "node " + num(c) + " is its own ancestor (cycle)");
            if (state[c] == 0) {
                state[c] = 1;
                stack.push_back({c, 0});
            }
        }
    }
    return Ok{};
}

InstanceCount count_instances(const Scene& scene) {
    // Post-order over the DAG with an explicit stack (memoised per node).
    const std::size_t n = scene.nodes.size();
    std::vector<InstanceCount> memo(n);
    std::vector<std::uint8_t> state(n, 0);  // 0 new, 1 on the stack, 2 done
    std::vector<std::pair<std::uint32_t, std::size_t>> stack;
    auto triangle_faces = [&](std::uint32_t s) -> std::uint64_t {
        return s < scene.shapes.size() && scene.shapes[s].mode == PrimitiveMode::Triangles
                   ? scene.shapes[s].mesh.face_count()
                   : 0;
    };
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
            for (const std::uint32_t s : nd.shapes) ic.faces = sat_add(ic.faces, triangle_faces(s));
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
    for (const std::uint32_t s : unplaced_shapes(scene))
        total.faces = sat_add(total.faces, triangle_faces(s));
    return total;
}

std::vector<bool> shapes_in_source_text(const Scene& scene) {
    std::vector<bool> held(scene.shapes.size(), false);
    for (const Node& n : scene.nodes)
        if (n.verbatim && n.extras_json.find("\"x3d_ifs_spans\"") != std::string::npos)
            for (const std::uint32_t s : n.shapes)
                if (s < held.size()) held[s] = true;
    return held;
}

std::vector<std::uint32_t> unplaced_shapes(const Scene& scene) {
    const std::vector<bool> reached = reachable_nodes(scene);
    std::vector<bool> placed(scene.shapes.size(), false);
    for (std::size_t i = 0; i < scene.nodes.size(); ++i)
        if (reached[i])
            for (const std::uint32_t s : scene.nodes[i].shapes)
                if (s < placed.size()) placed[s] = true;
    std::vector<std::uint32_t> out;
    for (std::uint32_t s = 0; s < placed.size(); ++s)
        if (!placed[s]) out.push_back(s);
    return out;
}

void for_each_instance(const Scene& scene,
                       const std::function<void(std::uint32_t shape, const Mat4& world)>& visit) {
    // A node whose path from its root is longer than the node count lies on a cycle
    // (only possible in an unchecked scene): it is not entered.
    const std::size_t n = scene.nodes.size();
    struct Item {
        std::uint32_t node;
        Mat4 parent;
        std::size_t depth;
    };
    std::vector<Item> stack;
    for (auto it = scene.roots.rbegin(); it != scene.roots.rend(); ++it)
        stack.push_back({*it, kIdentity4, 0});
    while (!stack.empty()) {
        const Item item = stack.back();
        stack.pop_back();
        if (item.node >= n || item.depth > n) continue;
        const Node& node = scene.nodes[item.node];
        const Mat4 world = mul(item.parent, node.transform.to_matrix());
        for (const std::uint32_t s : node.shapes)
            if (s < scene.shapes.size()) visit(s, world);
        for (auto it = node.children.rbegin(); it != node.children.rend(); ++it)
            stack.push_back({*it, world, item.depth + 1});
    }
    for (const std::uint32_t s : unplaced_shapes(scene)) visit(s, kIdentity4);
}

bool is_forest(const Scene& scene) {
    std::vector<std::uint32_t> parents(scene.nodes.size(), 0);
    for (const Node& n : scene.nodes)
        for (const std::uint32_t c : n.children)
            if (c < parents.size()) ++parents[c];
    for (const std::uint32_t r : scene.roots)
        if (r < parents.size()) ++parents[r];
    for (const std::uint32_t p : parents)
        if (p > 1) return false;
    return true;
}

Scene to_forest(const Scene& in) {
    // Copies in pre-order (a node, then each child's subtree in order), as a
    // recursive copy would number them.
    Scene out = in;
    out.nodes.clear();
    out.roots.clear();
    const std::size_t n = in.nodes.size();
    auto copy_node = [&](std::uint32_t from) {
        const auto id = static_cast<std::uint32_t>(out.nodes.size());
        out.nodes.push_back(in.nodes[from]);
        out.nodes.back().children.clear();
        return id;
    };
    struct Item {
        std::uint32_t from, to;
        std::size_t next, depth;
    };
    std::vector<Item> stack;
    for (const std::uint32_t r : in.roots) {
        if (r >= n) continue;
        out.roots.push_back(copy_node(r));
        stack.push_back({r, out.roots.back(), 0, 0});
        while (!stack.empty()) {
            Item& top = stack.back();
            const std::vector<std::uint32_t>& children = in.nodes[top.from].children;
            if (top.next == children.size() || top.depth > n) {
                stack.pop_back();
                continue;
            }
            const std::uint32_t c = children[top.next++];
            if (c >= n) continue;
            const std::uint32_t parent = top.to;
            const std::size_t depth = top.depth + 1;
            const std::uint32_t id = copy_node(c);  // may reallocate: `top` is not used after
            out.nodes[parent].children.push_back(id);
            stack.push_back({c, id, 0, depth});
        }
    }
    return out;
}

}  // namespace meshpost::detail
