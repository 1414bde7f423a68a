// SPDX-License-Identifier: Apache-2.0
#include "cli/report.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "meshpost/version.h"

using json = nlohmann::ordered_json;

namespace meshpost::cli {

std::string human_bytes(std::uint64_t b) {
    char buf[32];
    if (b < 1000)
        std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(b));
    else if (b < 1000 * 1000)
        std::snprintf(buf, sizeof buf, "%.1f kB", b / 1e3);
    else if (b < 1000ull * 1000 * 1000)
        std::snprintf(buf, sizeof buf, "%.1f MB", b / 1e6);
    else
        std::snprintf(buf, sizeof buf, "%.2f GB", b / 1e9);
    return buf;
}

std::string human_count(std::size_t n) {
    char buf[32];
    if (n < 10000)
        std::snprintf(buf, sizeof buf, "%zu", n);
    else if (n < 10'000'000)
        std::snprintf(buf, sizeof buf, "%.0fk", n / 1e3);
    else
        std::snprintf(buf, sizeof buf, "%.1fM", n / 1e6);
    return buf;
}

const char* kind_name(Diagnostic::Kind k) {
    switch (k) {
        case Diagnostic::Kind::Repair:
            return "repair";
        case Diagnostic::Kind::Loss:
            return "loss";
        case Diagnostic::Kind::Note:
            return "note";
        case Diagnostic::Kind::Warning:
            return "warning";
    }
    return "note";
}

namespace {

json location_json(const SourceLocation& w) {
    json j = json::object();
    if (!w.file.empty()) j["file"] = w.file;
    if (w.line) j["line"] = w.line;
    if (w.column) j["column"] = w.column;
    if (w.has_byte_offset) j["byte_offset"] = w.byte_offset;
    return j;
}

}  // namespace

bool utf8_locale() {
    // The first of LC_ALL, LC_CTYPE, LANG that is set decides, as setlocale would.
    for (const char* var : {"LC_ALL", "LC_CTYPE", "LANG"}) {
        const char* v = std::getenv(var);
        if (!v || !*v) continue;
        std::string s(v);
        std::transform(s.begin(), s.end(), s.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        return s.find("utf-8") != std::string::npos || s.find("utf8") != std::string::npos;
    }
    return false;
}

std::string summary_line(const FileResult& r) {
    std::ostringstream s;
    auto part = [](std::optional<std::uint64_t> bytes, std::size_t shapes, std::size_t faces,
                   bool with_shapes) {
        std::string t(1, '(');
        if (bytes) t += human_bytes(*bytes) + ", ";
        if (with_shapes) {
            t += std::to_string(shapes);
            t += shapes == 1 ? " shape, " : " shapes, ";
        }
        t += human_count(faces);
        t += faces == 1 ? " face)" : " faces)";
        return t;
    };
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.2f", r.seconds);
    const bool in_stdin = r.input == "-", out_stdout = r.output == "-";
    s << (in_stdin ? "stdin" : r.input) << " " << part(r.input_bytes, r.shapes, r.faces_in, true)
      << (utf8_locale() ? " \u2192 " : " -> ") << (out_stdout ? "stdout" : r.output) << " "
      << part(r.output_bytes, r.shapes, r.faces_out, false) << " in " << secs << " s";
    return s.str();
}

void print_stats_table(const FileResult& r, std::ostream& os) {
    for (const ShapeRefineReport& sr : r.shape_reports) {
        os << "shape " << sr.shape;
        if (sr.shape < r.shape_names.size() && !r.shape_names[sr.shape].empty())
            os << " \"" << r.shape_names[sr.shape] << "\"";
        os << ": " << sr.faces_in << " -> " << sr.faces_out << " faces, " << sr.vertices_in
           << " -> " << sr.vertices_out << " vertices" << (sr.refined ? "" : " (not refined)")
           << "\n";
        if (sr.stats.levels.empty()) continue;
        os << "  level threshold  edges  marked dilated  kept  1->2  1->3  1->4  tension fallback  "
              "faces_out    ms\n";
        for (const LevelStats& l : sr.stats.levels) {
            char line[256];
            std::snprintf(
                line, sizeof line,
                "  %5d %9s %6zu %7zu %7zu %5zu %5zu %5zu %5zu %8zu %8zu %10zu %5.0f\n", l.level,
                l.threshold > 1 ? "uniform" : std::to_string(l.threshold).substr(0, 4).c_str(),
                l.edges, l.edges_marked, l.edges_dilated, l.faces_kept, l.faces_1to2, l.faces_1to3,
                l.faces_1to4, l.tension_edges, l.fallback_edges, l.faces_out, l.seconds * 1e3);
            os << line;
        }
    }
}

json report_json(const JobOptions& o, const std::vector<FileResult>& results) {
    json j;
    j["schema"] = "meshpost-report";
    j["schema_version"] = 1;
    j["meshpost_version"] = kVersion;
    j["command"] = o.refine ? "refine" : "convert";
    json opts;
    const RefineOptions& ro = o.refine_options;
    opts["levels"] = ro.levels;
    opts["uniform"] = ro.uniform;
    opts["thresholds"] = ro.thresholds;
    opts["dilate"] = ro.dilate;
    opts["w"] = ro.w;
    opts["tension"] = {{"enabled", ro.tension.enabled},
                       {"a", ro.tension.a},
                       {"C", ro.tension.c},
                       {"alpha", ro.tension.alpha}};
    opts["weld"] = o.weld ? json(*o.weld) : json(nullptr);
    j["options"] = opts;
    json files = json::array();
    for (const FileResult& r : results) {
        json f;
        f["input"] = r.input;
        f["output"] = r.output;
        f["ok"] = r.ok;
        f["exit_code"] = r.exit_code;
        if (r.error) {
            f["error"] = {{"code", error_label(r)},
                          {"message", r.error->message},
                          {"location", location_json(r.error->where)},
                          {"text", error_text(r)}};
        }
        f["input_bytes"] = r.input_bytes;
        f["output_bytes"] = r.output_bytes;
        f["faces_in"] = r.faces_in;
        f["faces_out"] = r.faces_out;
        f["vertices_in"] = r.vertices_in;
        f["vertices_out"] = r.vertices_out;
        f["timings"] = {{"read", r.read_seconds},
                        {"refine", r.refine_seconds},
                        {"write", r.write_seconds},
                        {"total", r.seconds}};
        f["restore"] = {
            {"applied", r.restore.applied},          {"shapes", r.restore.shapes},
            {"vertices", r.restore.vertices},        {"vertices_moved", r.restore.moved},
            {"too_fine_shapes", r.restore.too_fine}, {"mean_move", r.restore.mean_move},
            {"max_move", r.restore.max_move},        {"seconds", r.restore.seconds}};
        json shapes = json::array();
        for (const ShapeRefineReport& sr : r.shape_reports) {
            json s;
            s["index"] = sr.shape;
            s["name"] = sr.shape < r.shape_names.size() ? r.shape_names[sr.shape] : "";
            s["refined"] = sr.refined;
            s["faces_in"] = sr.faces_in;
            s["faces_out"] = sr.faces_out;
            s["vertices_in"] = sr.vertices_in;
            s["vertices_out"] = sr.vertices_out;
            json levels = json::array();
            for (const LevelStats& l : sr.stats.levels) {
                levels.push_back(
                    {{"level", l.level},
                     {"threshold", l.threshold > 1 ? json(nullptr) : json(l.threshold)},
                     {"edges", l.edges},
                     {"edges_marked", l.edges_marked},
                     {"edges_dilated", l.edges_dilated},
                     {"faces_kept", l.faces_kept},
                     {"faces_1to2", l.faces_1to2},
                     {"faces_1to3", l.faces_1to3},
                     {"faces_1to4", l.faces_1to4},
                     {"boundary_edges", l.boundary_edges},
                     {"nonmanifold_edges", l.nonmanifold_edges},
                     {"tension_edges", l.tension_edges},
                     {"fallback_edges", l.fallback_edges},
                     {"connectivity_derived", l.connectivity_derived},
                     {"vertices_in", l.vertices_in},
                     {"vertices_out", l.vertices_out},
                     {"faces_in", l.faces_in},
                     {"faces_out", l.faces_out},
                     {"seconds", l.seconds}});
            }
            s["levels"] = levels;
            shapes.push_back(s);
        }
        f["shapes"] = shapes;
        json diags = json::array();
        for (const Diagnostic& d : r.diagnostics)
            diags.push_back({{"kind", kind_name(d.kind)},
                             {"message", d.message},
                             {"location", location_json(d.where)}});
        f["diagnostics"] = diags;
        files.push_back(f);
    }
    j["files"] = files;
    std::size_t failed = 0;
    for (const FileResult& r : results) failed += !r.ok;
    j["summary"] = {{"files", results.size()}, {"failed", failed}};
    return j;
}

namespace {

json directed_json(const DirectedDistance& d, double diag) {
    return {{"max", d.max},
            {"mean", d.mean},
            {"rms", d.rms},
            {"max_rel", diag > 0 ? d.max / diag : 0},
            {"mean_rel", diag > 0 ? d.mean / diag : 0},
            {"rms_rel", diag > 0 ? d.rms / diag : 0},
            {"normal_mean_deg", d.normal_mean_deg},
            {"normal_max_deg", d.normal_max_deg},
            {"area_samples", d.area_samples},
            {"vertex_samples", d.vertex_samples},
            {"edge_samples", d.edge_samples}};
}

}  // namespace

json quality_json(const QualityReport& q, const std::string& file_a, const std::string& file_b,
                  QualityJson fields) {
    const bool all = fields == QualityJson::Compare;
    auto mesh = [&](const std::string& file, std::size_t vertices, std::size_t faces) {
        return all ? json{{"file", file}, {"vertices", vertices}, {"faces", faces}}
                   : json{{"file", file}, {"faces", faces}, {"vertices", vertices}};
    };
    json j;
    j[all ? "a" : "input"] = mesh(file_a, q.vertices_a, q.faces_a);
    j[all ? "b" : "refined"] = mesh(file_b, q.vertices_b, q.faces_b);
    j[all ? "bbox_diagonal_a" : "bbox_diagonal"] = q.diagonal;
    if (all) j["hausdorff"] = q.hausdorff;
    j["hausdorff_rel"] = q.rel(q.hausdorff);
    if (all) {
        j["mean"] = q.mean;
        j["mean_rel"] = q.rel(q.mean);
        j["rms"] = q.rms;
    } else {
        j["refined_to_input_max_rel"] = q.rel(q.b_to_a.max);
    }
    j["rms_rel"] = q.rel(q.rms);
    j["normal_mean_deg"] = q.normal_mean_deg;
    if (all) {
        j["normal_max_deg"] = q.normal_max_deg;
        j["a_to_b"] = directed_json(q.a_to_b, q.diagonal);
        j["b_to_a"] = directed_json(q.b_to_a, q.diagonal);
        j["seconds"] = q.seconds;
    }
    return j;
}

json hard_surface_json(const HardSurfaceReport& h, const std::string& input,
                       const std::string& refined) {
    json j = quality_json(h.distance, input, refined, QualityJson::Check);
    const double kept = h.input_hard_length > 0 ? h.kept_hard_length / h.input_hard_length : 1;
    j["parts"] = h.parts;
    j["max_part_growth"] = h.max_part_growth;
    j["worst_part"] = h.worst_part;
    j["input_hard_edges"] = h.input_hard_edges;
    j["output_hard_edges"] = h.output_hard_edges;
    j["input_hard_length"] = h.input_hard_length;
    j["hard_length_kept"] = kept;
    j["uv_samples"] = h.uv_samples_used;
    if (h.uv_samples_used) {
        j["uv_mean"] = h.uv_mean;
        j["uv_p95"] = h.uv_p95;
        j["uv_max"] = h.uv_max;
    }
    j["flat_vertices"] = h.flat_vertices;
    j["flat_max_rel"] = h.flat_max_rel;
    j["flat_above_1e-6"] = h.flat_above_1e6;
    return j;
}

int report_error(Error e, const std::string& context) {
    e.message += context;
    std::cerr << "meshpost: " << e.to_string() << "\n";
    return exit_code_for(e, false);
}

}  // namespace meshpost::cli
