// SPDX-License-Identifier: Apache-2.0
// `meshpost info`: what is in a file, as text or JSON.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "cli/pipeline.h"
#include "refine/connectivity.h"

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace meshpost::cli {

int run_info(const std::string& input, const ReadOptions& read, bool as_json, double threshold) {
    Result<Decoded> d = [&]() -> Result<Decoded> { return read_scene(fs::path(input), read); }();
    if (!d) {
        Error e = std::move(d).error();
        if (e.message.ends_with(": nothing to refine"))  // the Draco reader's words
            e.message.replace(e.message.size() - 17, 17, "meshpost reads meshes with faces only");
        std::cerr << "meshpost: " << e.to_string() << "\n";
        return exit_code_for(e, false);
    }
    json j;
    j["file"] = input;
    j["format"] = d->scene.source_format;
    j["nodes"] = d->scene.nodes.size();
    j["materials"] = d->scene.materials.size();
    j["textures"] = d->scene.textures.size();
    json shapes = json::array();
    for (std::size_t i = 0; i < d->scene.shapes.size(); ++i) {
        const Shape& s = d->scene.shapes[i];
        const Mesh& m = s.mesh;
        json sj;
        sj["index"] = i;
        sj["name"] = s.name;
        sj["source_node"] = s.source_node;
        sj["mode"] = s.mode == PrimitiveMode::Triangles ? "triangles"
                     : s.mode == PrimitiveMode::Lines   ? "lines"
                                                        : "points";
        sj["vertices"] = m.vertex_count();
        sj["faces"] = m.face_count();
        json attrs = json::array();
        for (const AttributeChannel& a : m.attributes) {
            attrs.push_back({{"name", a.name},
                             {"components", a.components},
                             {"binding", a.binding == Binding::PerVertex ? "per-vertex"
                                         : a.binding == Binding::PerFace ? "per-face"
                                                                         : "per-corner"},
                             {"values", a.value_count()}});
        }
        sj["attributes"] = attrs;
        const Bounds b = bounds(m.positions);
        sj["bbox"] = {{"min", {b.min.x, b.min.y, b.min.z}},
                      {"max", {b.max.x, b.max.y, b.max.z}},
                      {"diagonal", b.diagonal()}};
        if (m.face_count() > 0 && validate(m)) {
            const auto c = detail::build_connectivity(m);
            sj["edges"] = c.edge_count;
            sj["boundary_edges"] = c.boundary_edges;
            sj["nonmanifold_edges"] = c.nonmanifold_edges;
            sj["nonmanifold_vertices"] = c.nonmanifold_vertices;
            std::map<std::uint32_t, std::size_t> hist;
            std::size_t isolated = 0;
            for (std::uint32_t v = 0; v < c.vertex_count; ++v) {
                if (c.vertex_kind[v] == detail::VertexKind::Isolated) {
                    ++isolated;
                    continue;
                }
                ++hist[c.valence[v]];
            }
            json vh = json::object();
            for (const auto& [k, n] : hist) vh[std::to_string(k)] = n;
            sj["valence_histogram"] = vh;
            sj["isolated_vertices"] = isolated;
            // Flatness n1·n2 of interior edges in 10 bins over [-1, 1].
            std::vector<std::size_t> bins(10, 0);
            std::size_t rough = 0, interior = 0;
            for (std::uint32_t e = 0; e < c.edge_count; ++e) {
                if (c.edge_flags[e]) continue;
                const std::uint32_t h = c.edge_half[e];
                auto normal = [&](std::uint32_t f) {
                    const Vec3f &p = m.positions[m.indices[3 * f]],
                                &q = m.positions[m.indices[3 * f + 1]],
                                &r = m.positions[m.indices[3 * f + 2]];
                    const double ux = q.x - p.x, uy = q.y - p.y, uz = q.z - p.z, vx = r.x - p.x,
                                 vy = r.y - p.y, vz = r.z - p.z;
                    double n[3] = {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
                    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                    if (l > 0) n[0] /= l, n[1] /= l, n[2] /= l;
                    return std::array<double, 3>{n[0], n[1], n[2]};
                };
                const auto n1 = normal(h / 3), n2 = normal(c.twin[h] / 3);
                const double tau = n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2];
                ++interior;
                rough += !(tau > threshold);
                bins[std::min<std::size_t>(9, std::size_t(std::max(0.0, (tau + 1) * 5)))]++;
            }
            sj["flatness"] = {{"threshold", threshold},
                              {"interior_edges", interior},
                              {"rough_edges", rough},
                              {"histogram_bins", "10 bins of n1.n2 over [-1, 1]"},
                              {"histogram", bins}};
        }
        shapes.push_back(sj);
    }
    j["shapes"] = shapes;
    json diags = json::array();
    for (const Diagnostic& dg : d->diagnostics) diags.push_back(dg.to_string());
    j["diagnostics"] = diags;
    if (as_json) {
        std::cout << j.dump(2) << "\n";
        return kExitOk;
    }
    auto count = [](std::size_t n, const char* one, const char* many) {
        return std::to_string(n) + " " + (n == 1 ? one : many);
    };
    std::cout << (input == "-" ? "stdin" : input) << ": " << d->scene.source_format << ", "
              << count(d->scene.shapes.size(), "shape", "shapes") << ", "
              << count(d->scene.nodes.size(), "node", "nodes") << ", "
              << count(d->scene.materials.size(), "material", "materials") << ", "
              << count(d->scene.textures.size(), "texture", "textures") << "\n";
    for (const auto& sj : j["shapes"]) {
        std::cout << "shape " << sj["index"].get<int>() << " \"" << sj["name"].get<std::string>()
                  << "\" (" << sj["mode"].get<std::string>() << "): " << sj["vertices"]
                  << " vertices, " << sj["faces"] << " faces\n";
        for (const auto& a : sj["attributes"])
            std::cout << "  attribute " << a["name"].get<std::string>() << ": " << a["components"]
                      << " x " << a["values"] << " " << a["binding"].get<std::string>() << "\n";
        std::cout << "  bbox " << sj["bbox"]["min"].dump() << " .. " << sj["bbox"]["max"].dump()
                  << ", diagonal " << sj["bbox"]["diagonal"] << "\n";
        if (sj.contains("edges")) {
            std::cout << "  edges " << sj["edges"] << ", boundary " << sj["boundary_edges"]
                      << ", non-manifold " << sj["nonmanifold_edges"] << ", non-manifold vertices "
                      << sj["nonmanifold_vertices"] << ", isolated vertices "
                      << sj["isolated_vertices"] << "\n";
            std::cout << "  valence";
            for (const auto& [k, n] : sj["valence_histogram"].items())
                std::cout << " " << k << ":" << n;
            std::cout << "\n  flatness: " << sj["flatness"]["rough_edges"] << " of "
                      << sj["flatness"]["interior_edges"]
                      << " interior edges rough at n1.n2 <= " << threshold
                      << "\n  flatness histogram (n1.n2 bin: edges):";
            const auto& bins = sj["flatness"]["histogram"];
            for (std::size_t b = 0; b < bins.size(); ++b) {
                char label[48];
                std::snprintf(label, sizeof label, " [%.1f,%.1f%c:", -1 + 0.2 * double(b),
                              -1 + 0.2 * double(b + 1), b + 1 == bins.size() ? ']' : ')');
                std::cout << label << bins[b].get<std::size_t>();
            }
            std::cout << "\n";
        }
    }
    for (const auto& dg : j["diagnostics"]) std::cout << dg.get<std::string>() << "\n";
    return kExitOk;
}

}  // namespace meshpost::cli
