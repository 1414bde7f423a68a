// SPDX-License-Identifier: Apache-2.0
// `meshpost info`: what is in a file, as text or JSON.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "cli/inputs.h"
#include "cli/pipeline.h"
#include "cli/report.h"
#include "meshpost/inspect.h"

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace meshpost::cli {

int run_info(const std::string& input, const ReadOptions& read, bool as_json, double threshold) {
    ReadOptions with_points = read;
    with_points.point_clouds = true;  // described, not refused (review L8)
    std::uint64_t bytes = 0;
    Result<Decoded> d = read_input(input, with_points, &bytes);
    if (!d) {
        Error e = std::move(d).error();
        reword_for_command(e, "info");
        std::cerr << "meshpost: " << e.to_string() << "\n";
        return exit_code_for(e, false);
    }
    json j;
    j["file"] = input;
    j["bytes"] = bytes;
    j["format"] = to_string(d->scene.source_format);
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
        // The refiner's own connectivity and flatness test (level 1 before dilation,
        // default rules, the shape's creaseAngle as refine uses it), and n1·n2 of the
        // manifold edges in 10 bins over [-1, 1].
        const RefineOptions ro = options_for_shape(RefineOptions{}, s);
        if (const MeshSummary sum = summarize(m, threshold, ro); sum.has_connectivity) {
            sj["edges"] = sum.edges;
            sj["boundary_edges"] = sum.boundary_edges;
            sj["nonmanifold_edges"] = sum.nonmanifold_edges;
            sj["nonmanifold_vertices"] = sum.nonmanifold_vertices;
            json vh = json::object();
            for (const auto& [k, n] : sum.valence_histogram) vh[std::to_string(k)] = n;
            sj["valence_histogram"] = vh;
            sj["isolated_vertices"] = sum.isolated_vertices;
            const FlatnessSummary& fs = sum.flatness;
            sj["flatness"] = {{"threshold", threshold},
                              {"edges", fs.edges},
                              {"interior_edges", fs.interior_edges},
                              {"rough_edges", fs.rough_edges},
                              {"histogram_bins", "10 bins of n1.n2 over [-1, 1]"},
                              {"histogram", fs.histogram}};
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
    std::cout << (input == "-" ? "stdin" : input) << " (" << human_bytes(bytes)
              << "): " << to_string(d->scene.source_format) << ", "
              << count(d->scene.shapes.size(), "shape", "shapes") << ", "
              << count(d->scene.nodes.size(), "node", "nodes") << ", "
              << count(d->scene.materials.size(), "material", "materials") << ", "
              << count(d->scene.textures.size(), "texture", "textures") << "\n";
    for (const auto& sj : j["shapes"]) {
        const std::string mode = sj["mode"].get<std::string>();
        std::cout << "shape " << sj["index"].get<int>() << " \"" << sj["name"].get<std::string>()
                  << "\" (" << mode << ")";
        if (mode == "points" && !sj["source_node"].get<std::string>().empty())
            std::cout << " from " << sj["source_node"].get<std::string>();
        if (mode == "points")
            std::cout << ": " << count(sj["vertices"].get<std::size_t>(), "point", "points")
                      << "\n";
        else
            std::cout << ": " << count(sj["vertices"].get<std::size_t>(), "vertex", "vertices")
                      << ", " << count(sj["faces"].get<std::size_t>(), "face", "faces") << "\n";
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
                      << sj["flatness"]["edges"] << " edges rough at n1.n2 <= " << threshold
                      << " (what refine marks at level 1 before dilation)"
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
