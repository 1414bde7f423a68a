// SPDX-License-Identifier: Apache-2.0
#include "io/x3d/routes.h"

#include <cctype>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "io/x3d/ifs_builder.h"

namespace meshpost::detail {
namespace {

struct Route {
    std::string from_node, from_field, to_node, to_field;
};

// "ROUTE A.f TO B.g" (classic, white space and commas between the words).
bool parse_classic(std::string_view t, Route& r) {
    std::vector<std::string> w;
    std::string cur;
    for (const char c : t) {
        if (std::isspace(static_cast<unsigned char>(c)) || c == ',' || c == '.') {
            if (!cur.empty()) w.push_back(std::move(cur));
            cur.clear();
            if (c == '.') w.emplace_back(".");
        } else {
            cur += c;
        }
    }
    if (!cur.empty()) w.push_back(cur);
    if (w.size() != 8 || w[0] != "ROUTE" || w[2] != "." || w[4] != "TO" || w[6] != ".")
        return false;
    r = {w[1], w[3], w[5], w[7]};
    return true;
}

std::string xml_attribute(std::string_view t, std::string_view name) {
    for (std::size_t k = t.find(name); k != std::string_view::npos; k = t.find(name, k + 1)) {
        std::size_t p = k + name.size();
        if (k > 0 && std::isalnum(static_cast<unsigned char>(t[k - 1]))) continue;
        while (p < t.size() && std::isspace(static_cast<unsigned char>(t[p]))) ++p;
        if (p >= t.size() || t[p] != '=') continue;
        ++p;
        while (p < t.size() && std::isspace(static_cast<unsigned char>(t[p]))) ++p;
        if (p >= t.size() || (t[p] != '\'' && t[p] != '"')) continue;
        const std::size_t e = t.find(t[p], p + 1);
        if (e == std::string_view::npos) return {};
        return std::string(t.substr(p + 1, e - p - 1));
    }
    return {};
}

}  // namespace

std::size_t warn_routes_into_changed_coordinates(const Scene& scene,
                                                 const std::vector<bool>& changed,
                                                 Diagnostics& diagnostics) {
    std::set<std::string> names, normals;
    for (std::size_t i = 0; i < scene.shapes.size() && i < changed.size(); ++i) {
        if (!changed[i]) continue;
        if (!scene.shapes[i].coord_name.empty()) names.insert(scene.shapes[i].coord_name);
        // A DEF'd Normal (the writers DEF it again): a NormalInterpolator's target.
        const std::string normal = channel_def(scene.shapes[i].extras_json, "normal");
        if (!normal.empty()) normals.insert(normal);
    }
    if (names.empty() && normals.empty()) return 0;
    std::size_t n = 0;
    for (const Node& node : scene.nodes) {
        if (!node.verbatim || type_name(node) != "ROUTE") continue;
        const std::string& t = node.verbatim->text;
        Route r;
        if (node.verbatim->syntax == Format::X3d) {
            r = {xml_attribute(t, "fromNode"), xml_attribute(t, "fromField"),
                 xml_attribute(t, "toNode"), xml_attribute(t, "toField")};
        } else if (!parse_classic(t, r)) {
            continue;
        }
        const bool points =
            (r.to_field == "set_point" || r.to_field == "point") && names.count(r.to_node);
        const bool vectors =
            (r.to_field == "set_vector" || r.to_field == "vector") && normals.count(r.to_node);
        if (!points && !vectors) continue;
        const char* what =
            points ? "the points of a refined Coordinate" : "the vectors of a refined Normal";
        diagnostics.push_back(
            {Diagnostic::Kind::Warning,
             "ROUTE " + r.from_node + "." + r.from_field + " TO " + r.to_node + "." + r.to_field +
                 " sets " + what +
                 " to keyframes of the unrefined size; "
                 "the interpolator's keyframes are not refined, so the animation no longer fits "
                 "the mesh",
             {}});
        ++n;
    }
    return n;
}

}  // namespace meshpost::detail
