// SPDX-License-Identifier: Apache-2.0
// `meshpost roundtrip ORIGINAL`: the experiment of the paper (Cheang et al. 2000,
// Table 1), end to end — simplify, Draco-compress and decode, refine uniformly and
// adaptively (with and without tension), compare every result with the original —
// plus the error columns the paper lacks. --sweep adds a threshold sweep and an
// SVG plot of error against face count.
#include <OpenMesh/Core/System/omstream.hh>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/cli.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"
#include "core/atomic_file.h"
#include "meshpost/experiment/simplify.h"
#include "meshpost/refine.h"

namespace meshpost::cli {
namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Row {
    std::string step;  ///< "Original", "Simplified", "Uniform MBS", "Adaptive", ...
    int levels = 0;
    std::string thresholds;  ///< "" or "0.75,0.85"
    bool tension = false;
    std::size_t vertices = 0, faces = 0;
    std::size_t uniform_faces = 0;  ///< faces of uniform MBS at the same level (0 = n/a)
    bool compared = false;
    QualityReport q;
    double step_seconds = 0;
};

Row make_row(std::string step, int levels = 0, std::string thresholds = {}, bool tension = false) {
    Row r;
    r.step = std::move(step);
    r.levels = levels;
    r.thresholds = std::move(thresholds);
    r.tension = tension;
    return r;
}

std::string schedule(const std::vector<double>& t, int levels) {
    std::string s;
    for (int l = 0; l < levels; ++l) {
        const double v =
            t.empty() ? 0.75 : t[std::min<std::size_t>(static_cast<std::size_t>(l), t.size() - 1)];
        char buf[32];
        std::snprintf(buf, sizeof buf, "%s%g", l ? "," : "", v);
        s += buf;
    }
    return s;
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

std::string command_of(const RoundtripArgs& a) {
    std::ostringstream s;
    s << "meshpost roundtrip " << a.original;
    if (a.faces)
        s << " --faces " << a.faces;
    else
        s << " --ratio " << a.ratio;
    s << " --qp " << a.qp << " --thresholds "
      << schedule(a.thresholds, static_cast<int>(a.thresholds.size())) << " --levels " << a.levels;
    if (a.samples) s << " --samples " << a.samples;
    if (a.max_normal_deviation_deg != 60)
        s << " --max-normal-deviation " << a.max_normal_deviation_deg;
    if (a.min_aspect_ratio > 0) s << " --aspect " << a.min_aspect_ratio;
    if (a.sweep) s << " --sweep";
    return s.str();
}

std::string markdown(const RoundtripArgs& a, const std::vector<Row>& rows, double diag,
                     std::size_t target, std::size_t refused) {
    std::ostringstream s;
    s << "Round trip of `" << std::filesystem::path(a.original).filename().string() << "`: `"
      << command_of(a)
      << "`\n\nErrors are symmetric (both directions) against the original, relative to the "
         "original's "
         "bounding-box diagonal ("
      << fmt("%.6g", diag)
      << "); normal deviation is the mean / max angle between a sample's face and its "
         "closest face. Time is the step's own time (read, simplify, encode+decode, refine). "
         "Simplification: OpenMesh "
         "quadric decimater to "
      << target << " faces; " << refused
      << " non-manifold faces refused by OpenMesh (dropped). Uniform MBS is "
         "plain modified butterfly (no tension).\n\n";
    s << "| Step | Levels | Thresholds | Tension | Vertices | Faces | Faces vs uniform | Hausdorff "
         "(% diag) | "
         "RMS (% diag) | Normal dev. mean / max (deg) | Time (s) |\n";
    s << "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Row& r : rows) {
        s << "| " << r.step << " | " << (r.levels ? std::to_string(r.levels) : "") << " | "
          << r.thresholds << " | " << (r.levels ? (r.tension ? "on" : "off") : "") << " | "
          << r.vertices << " | " << r.faces << " | "
          << (r.uniform_faces ? fmt("%.1f %%", 100.0 * double(r.faces) / double(r.uniform_faces))
                              : "")
          << " | ";
        if (r.compared) {
            s << fmt("%.4f", 100 * r.q.rel(r.q.hausdorff)) << " | "
              << fmt("%.4f", 100 * r.q.rel(r.q.rms)) << " | " << fmt("%.2f", r.q.normal_mean_deg)
              << " / " << fmt("%.1f", r.q.normal_max_deg);
        } else {
            s << " |  | ";
        }
        s << " | " << fmt("%.3f", r.step_seconds) << " |\n";
    }
    return s.str();
}

json row_json(const Row& r) {
    json j{{"step", r.step},       {"levels", r.levels},     {"thresholds", r.thresholds},
           {"tension", r.tension}, {"vertices", r.vertices}, {"faces", r.faces}};
    if (r.uniform_faces) j["faces_vs_uniform"] = double(r.faces) / double(r.uniform_faces);
    if (r.compared) {
        j["hausdorff"] = r.q.hausdorff;
        j["hausdorff_rel"] = r.q.rel(r.q.hausdorff);
        j["rms"] = r.q.rms;
        j["rms_rel"] = r.q.rel(r.q.rms);
        j["mean_rel"] = r.q.rel(r.q.mean);
        j["a_to_b_max_rel"] = r.q.rel(r.q.a_to_b.max);
        j["b_to_a_max_rel"] = r.q.rel(r.q.b_to_a.max);
        j["normal_mean_deg"] = r.q.normal_mean_deg;
        j["normal_max_deg"] = r.q.normal_max_deg;
        j["compare_seconds"] = r.q.seconds;
    }
    j["seconds"] = r.step_seconds;
    return j;
}

struct SweepPoint {
    bool uniform = false;
    double threshold = 0;
    std::size_t faces = 0;
    double hausdorff_rel = 0, rms_rel = 0;
};

/// Error (% of the diagonal) against faces: RMS solid, Hausdorff dashed; uniform
/// MBS per level and adaptive per threshold.
std::string svg_plot(const std::vector<SweepPoint>& pts, const std::string& title) {
    const double w = 720, h = 460, l = 80, r = 30, t = 40, b = 60;
    double xmax = 1, ymax = 1e-9;
    for (const auto& p : pts) {
        xmax = std::max(xmax, double(p.faces));
        ymax = std::max({ymax, 100 * p.hausdorff_rel, 100 * p.rms_rel});
    }
    xmax *= 1.05;
    ymax *= 1.1;
    auto px = [&](double v) { return l + (w - l - r) * v / xmax; };
    auto py = [&](double v) { return h - b - (h - t - b) * v / ymax; };
    std::ostringstream s;
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
         "fill=\"white\"/>\n";
    s << "<text x=\"" << w / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">" << title
      << "</text>\n";
    s << "<line x1=\"" << l << "\" y1=\"" << h - b << "\" x2=\"" << w - r << "\" y2=\"" << h - b
      << "\" stroke=\"black\"/>\n<line x1=\"" << l << "\" y1=\"" << t << "\" x2=\"" << l
      << "\" y2=\"" << h - b << "\" stroke=\"black\"/>\n";
    for (int i = 0; i <= 5; ++i) {
        const double xv = xmax * i / 5, yv = ymax * i / 5;
        s << "<text x=\"" << px(xv) << "\" y=\"" << h - b + 18 << "\" text-anchor=\"middle\">"
          << static_cast<long long>(xv) << "</text>\n";
        s << "<text x=\"" << l - 6 << "\" y=\"" << py(yv) + 4 << "\" text-anchor=\"end\">"
          << fmt("%.3g", yv) << "</text>\n<line x1=\"" << l << "\" y1=\"" << py(yv) << "\" x2=\""
          << w - r << "\" y2=\"" << py(yv) << "\" stroke=\"#ddd\"/>\n";
    }
    s << "<text x=\"" << (l + w - r) / 2 << "\" y=\"" << h - 15
      << "\" text-anchor=\"middle\">faces</text>\n";
    s << "<text transform=\"translate(20," << (t + h - b) / 2
      << ") rotate(-90)\" text-anchor=\"middle\">error, % of bounding-box diagonal</text>\n";
    struct Series {
        bool uniform;
        bool hausdorff;
        const char* colour;
        const char* label;
    };
    const Series series[] = {{true, false, "#1f77b4", "uniform MBS, RMS"},
                             {true, true, "#1f77b4", "uniform MBS, Hausdorff"},
                             {false, false, "#d62728", "adaptive (tension), RMS"},
                             {false, true, "#d62728", "adaptive (tension), Hausdorff"}};
    int legend = 0;
    for (const Series& se : series) {
        std::vector<SweepPoint> p;
        for (const auto& q : pts)
            if (q.uniform == se.uniform) p.push_back(q);
        std::sort(p.begin(), p.end(),
                  [](const SweepPoint& a, const SweepPoint& c) { return a.faces < c.faces; });
        if (p.empty()) continue;
        s << "<polyline fill=\"none\" stroke=\"" << se.colour << "\" stroke-width=\"2\""
          << (se.hausdorff ? " stroke-dasharray=\"6,4\"" : "") << " points=\"";
        for (const auto& q : p)
            s << px(double(q.faces)) << ","
              << py(100 * (se.hausdorff ? q.hausdorff_rel : q.rms_rel)) << " ";
        s << "\"/>\n";
        for (const auto& q : p) {
            const double y = py(100 * (se.hausdorff ? q.hausdorff_rel : q.rms_rel));
            s << "<circle cx=\"" << px(double(q.faces)) << "\" cy=\"" << y << "\" r=\"3\" fill=\""
              << se.colour << "\"/>\n";
            if (!se.uniform && !se.hausdorff)
                s << "<text x=\"" << px(double(q.faces)) + 4 << "\" y=\"" << y + 14
                  << "\" font-size=\"10\" fill=\"" << se.colour << "\">" << fmt("%g", q.threshold)
                  << "</text>\n";
        }
        const double ly = t + 10 + 16 * legend++;
        s << "<line x1=\"" << w - r - 200 << "\" y1=\"" << ly << "\" x2=\"" << w - r - 170
          << "\" y2=\"" << ly << "\" stroke=\"" << se.colour << "\" stroke-width=\"2\""
          << (se.hausdorff ? " stroke-dasharray=\"6,4\"" : "") << "/>\n<text x=\"" << w - r - 164
          << "\" y=\"" << ly + 4 << "\">" << se.label << "</text>\n";
    }
    s << "</svg>\n";
    return s.str();
}

Status write_text(const std::string& file, const std::string& text) {
    const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(text.data()),
                                              text.size());
    const detail::PendingFile f{file, bytes};
    return detail::write_files_atomically(std::span(&f, 1));
}

int fail(const Error& e, bool writing) {
    std::cerr << "meshpost: " << e.to_string() << "\n";
    return exit_code_for(e, writing);
}

}  // namespace

int run_roundtrip(const RoundtripArgs& a) {
    // Its output files never replace the original (or each other).
    {
        std::error_code ec;
        std::vector<std::pair<const char*, const std::string*>> outs = {{"--markdown", &a.markdown},
                                                                        {"--json", &a.json},
                                                                        {"--plot", &a.plot},
                                                                        {"--decoded", &a.decoded},
                                                                        {"--images", &a.images}};
        for (std::size_t i = 0; i < outs.size(); ++i) {
            const std::string& p = *outs[i].second;
            if (p.empty()) continue;
            if (std::filesystem::exists(p, ec) && std::filesystem::equivalent(p, a.original, ec))
                return fail(make_error(ErrorCode::Usage,
                                       std::string(outs[i].first) + " " + p +
                                           " is the original; writing it would replace it"),
                            false);
            for (std::size_t j = 0; j < i; ++j)
                if (*outs[j].second == p)
                    return fail(
                        make_error(ErrorCode::Usage, std::string(outs[j].first) + " and " +
                                                         outs[i].first + " both write " + p),
                        false);
        }
    }
    const auto t_read = Clock::now();
    auto original_r = read_flat_mesh(a.original, a.read, "roundtrip");
    if (!original_r) return fail(original_r.error(), false);
    const Mesh original = std::move(original_r).value();
    const double read_seconds = since(t_read);

    std::size_t target = a.faces;
    if (target == 0) {
        if (!(a.ratio >= 1))
            return fail(make_error(ErrorCode::Usage, "--ratio must be >= 1"), false);
        target = static_cast<std::size_t>(std::llround(double(original.face_count()) / a.ratio));
    }
    if (target < 4)
        // Name the file and its count: the review's 3-face input got the bare sentence.
        return fail(make_error(ErrorCode::Usage,
                               "the simplified mesh would have fewer than 4 faces (" +
                                   std::to_string(target) + " of the input's " +
                                   std::to_string(original.face_count()) +
                                   (a.faces == 0 ? "; lower --ratio" : "; raise --faces") + ")",
                               SourceLocation{a.original}),
                    false);

    QualityOptions qo;
    qo.samples = a.samples;
    std::vector<Row> rows;
    auto add = [&](Row row, const Mesh* m) -> Status {
        if (m) {
            row.vertices = m->vertex_count();
            row.faces = m->face_count();
            MESHPOST_ASSIGN_OR_RETURN(row.q, compare(original, *m, qo));
            row.compared = true;
        }
        rows.push_back(std::move(row));
        return Ok{};
    };
    Row orig = make_row("Original");
    orig.vertices = original.vertex_count();
    orig.faces = original.face_count();
    orig.step_seconds = read_seconds;
    rows.push_back(orig);

    SimplifyOptions so;
    so.target_faces = target;
    so.max_normal_deviation_deg = a.max_normal_deviation_deg;
    so.min_aspect_ratio = a.min_aspect_ratio;
    // OpenMesh prints "PolyMeshT::add_face: complex vertex" (its omerr stream) for
    // every face it refuses: silenced here, the count is our own note below.
    const bool omerr_was_on = omerr().is_enabled();
    omerr().disable();
    auto simplified_r = simplify(original, so);
    if (omerr_was_on) omerr().enable();
    if (!simplified_r) {
        Error e = std::move(simplified_r).error();
        e.where.file = a.original;
        return fail(e, false);
    }
    Simplified simplified = std::move(simplified_r).value();
    if (simplified.refused_faces > 0)
        std::cerr << "meshpost: note: OpenMesh refused " << simplified.refused_faces
                  << " non-manifold faces of " << a.original
                  << "; they are not in the simplified mesh\n";
    if (a.decode_only && a.decoded.empty())
        return fail(make_error(ErrorCode::Usage, "--decode-only needs --decoded FILE"), false);
    if (!a.decode_only) {
        Row r = make_row("Simplified");
        r.step_seconds = simplified.seconds;
        if (const Status s = add(r, &simplified.mesh); !s) return fail(s.error(), false);
    }
    if (simplified.mesh.face_count() < original.face_count()) {
        // The simplification's error goes into the Draco file (Mesh::source_error):
        // refine bounds its new points by it (docs/algorithm.md §3c). The table's
        // Simplified row has measured it already, unless --decode-only left it out.
        if (!a.decode_only) {
            simplified.mesh.source_error = rows.back().q.rms;
        } else {
            QualityOptions eo;
            eo.samples = 100'000;
            auto e = compare(original, simplified.mesh, eo);
            if (!e) return fail(e.error(), false);
            simplified.mesh.source_error = e->rms;
        }
    }

    Mesh base = simplified.mesh;
    const bool decoded_is_drc = std::filesystem::path(a.decoded).extension() == ".drc";
    if (!a.decoded.empty() && decoded_is_drc && a.qp == 0)
        return fail(make_error(ErrorCode::Usage, "--decoded FILE.drc needs --qp above 0"), false);
    if (a.qp > 0) {
        const auto t0 = Clock::now();
        WriteOptions wo;
        wo.format = Format::Drc;
        wo.draco_position_bits = a.qp;
        Diagnostics diags;
        auto bytes = encode_scene(Scene::from_mesh(simplified.mesh), wo, diags);
        if (!bytes) return fail(bytes.error(), true);
        auto decoded = read_scene(std::span<const std::uint8_t>(*bytes), "simplified.drc");
        if (!decoded) return fail(decoded.error(), false);
        auto flat = flatten(decoded->scene, {.keep_attributes = false});
        if (!flat) return fail(flat.error(), false);
        base = std::move(flat).value();
        if (!a.decoded.empty() && decoded_is_drc)
            if (const Status s = write_text(a.decoded, std::string(bytes->begin(), bytes->end()));
                !s)
                return fail(s.error(), true);
        Row r = make_row("Draco qp " + std::to_string(a.qp) + " (" + std::to_string(bytes->size()) +
                         " bytes)");
        r.step_seconds = since(t0);
        if (a.decode_only) {
            r.vertices = base.vertex_count();
            r.faces = base.face_count();
            rows.push_back(std::move(r));
        } else if (const Status s = add(r, &base); !s) {
            return fail(s.error(), false);
        }
    }
    if (!a.decoded.empty() && !decoded_is_drc) {
        const auto w = write_scene(Scene::from_mesh(base), a.decoded);
        if (!w) return fail(w.error(), true);
    }
    if (a.decode_only) {
        std::cout << a.decoded << ": " << base.vertex_count() << " vertices, " << base.face_count()
                  << " faces (simplified from " << original.face_count() << " to target " << target
                  << ", " << simplified.refused_faces << " non-manifold faces refused)\n";
        return kExitOk;
    }

    Mesh last_uniform, last_adaptive;
    std::vector<SweepPoint> sweep;
    for (int l = 1; l <= a.levels; ++l) {
        RefineOptions uo;
        uo.levels = l;
        uo.max_output_faces = a.max_output_faces;
        uo.uniform = true;
        uo.tension = Tension::off();
        auto t0 = Clock::now();
        auto u = refine(base, uo);
        if (!u) return fail(u.error(), false);
        Row ur = make_row("Uniform MBS", l);
        ur.step_seconds = since(t0);
        if (const Status s = add(ur, &u->mesh); !s) return fail(s.error(), false);
        const std::size_t uniform_faces = u->mesh.face_count();
        sweep.push_back({true, 2, uniform_faces, rows.back().q.rel(rows.back().q.hausdorff),
                         rows.back().q.rel(rows.back().q.rms)});
        if (l == a.levels) last_uniform = std::move(u->mesh);

        for (const bool tension : {true, false}) {
            RefineOptions ao;
            ao.levels = l;
            ao.max_output_faces = a.max_output_faces;
            ao.thresholds = a.thresholds;
            ao.tension = tension ? Tension{} : Tension::off();
            ao.source_error = -1;  // the rows show these thresholds and this tension
            t0 = Clock::now();
            auto ad = refine(base, ao);
            if (!ad) return fail(ad.error(), false);
            Row ar = make_row("Adaptive", l, schedule(a.thresholds, l), tension);
            ar.uniform_faces = uniform_faces;
            ar.step_seconds = since(t0);
            if (const Status s = add(ar, &ad->mesh); !s) return fail(s.error(), false);
            if (l == a.levels && tension) last_adaptive = std::move(ad->mesh);
        }
    }

    if (a.sweep) {
        for (const double t : {0.0, 0.5, 0.7, 0.8, 0.85, 0.9, 0.95, 0.98, 0.995}) {
            RefineOptions ao;
            ao.levels = a.levels;
            ao.max_output_faces = a.max_output_faces;
            ao.thresholds = {t};
            ao.source_error = -1;  // the sweep is over level 1's threshold
            auto ad = refine(base, ao);
            if (!ad) return fail(ad.error(), false);
            auto q = compare(original, ad->mesh, qo);
            if (!q) return fail(q.error(), false);
            sweep.push_back(
                {false, t, ad->mesh.face_count(), q->rel(q->hausdorff), q->rel(q->rms)});
        }
    }

    const double diag =
        rows.size() > 1 ? rows[1].q.diagonal : bounds(original.positions).diagonal();
    std::string md = markdown(a, rows, diag, target, simplified.refused_faces);
    if (a.sweep) {
        std::ostringstream sw;
        sw << "\nSweep: uniform MBS per level, and adaptive with tension at " << a.levels
           << " levels with one threshold for every level:\n\n"
           << "| Refinement | Threshold | Faces | Hausdorff (% diag) | RMS (% diag) "
              "|\n|---|---:|---:|---:|---:|\n";
        for (const auto& p : sweep)
            sw << "| " << (p.uniform ? "uniform" : "adaptive") << " | "
               << (p.uniform ? "" : fmt("%g", p.threshold)) << " | " << p.faces << " | "
               << fmt("%.4f", 100 * p.hausdorff_rel) << " | " << fmt("%.4f", 100 * p.rms_rel)
               << " |\n";
        md += sw.str();
    }
    std::cout << md;
    if (!a.markdown.empty())
        if (const Status s = write_text(a.markdown, md); !s) return fail(s.error(), true);
    if (!a.json.empty()) {
        json j;
        j["command"] = command_of(a);
        j["original"] = a.original;
        j["target_faces"] = target;
        j["qp"] = a.qp;
        j["bbox_diagonal"] = diag;
        j["refused_faces"] = simplified.refused_faces;
        j["rows"] = json::array();
        for (const Row& r : rows) j["rows"].push_back(row_json(r));
        if (a.sweep) {
            j["sweep"] = json::array();
            for (const auto& p : sweep)
                j["sweep"].push_back({{"refinement", p.uniform ? "uniform" : "adaptive"},
                                      {"threshold", p.uniform ? json() : json(p.threshold)},
                                      {"faces", p.faces},
                                      {"hausdorff_rel", p.hausdorff_rel},
                                      {"rms_rel", p.rms_rel}});
        }
        if (const Status s = write_text(a.json, j.dump(2) + "\n"); !s) return fail(s.error(), true);
    }
    if (!a.plot.empty()) {
        const std::string title = std::filesystem::path(a.original).filename().string() +
                                  ": error against faces (" + std::to_string(a.levels) + " levels)";
        if (const Status s = write_text(a.plot, svg_plot(sweep, title)); !s)
            return fail(s.error(), true);
    }
    if (!a.images.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(a.images, ec);
        RenderOptions ro;
        ro.width = ro.height = 600;
        ro.view = a.view;
        if (std::abs(a.view[0]) < 1e-9 && std::abs(a.view[2]) < 1e-9) ro.up = {0, 0, -1};
        {
            // The same camera for every panel: the original fills its panel.
            const RenderPart part{&original, ro.surface, nullptr,     nullptr,
                                  true,      true,       std::nullopt};
            ro.frame = fit_frame(std::span<const RenderPart>(&part, 1), ro);
        }
        std::vector<Image> pics;
        const char* labels[] = {"original", "decoded", "uniform MBS", "adaptive (tension)"};
        int panel = 0;
        for (const Mesh* m :
             {&original, static_cast<const Mesh*>(&base), static_cast<const Mesh*>(&last_uniform),
              static_cast<const Mesh*>(&last_adaptive)}) {
            // A wireframe denser than about one edge per 20 pixels is just black.
            ro.wireframe = m->face_count() * 20 < std::size_t{ro.width} * ro.height;
            auto im = render(*m, ro);
            if (!im) return fail(im.error(), false);
            pics.push_back(with_caption(
                *im,
                std::string(labels[panel++]) + "\n" + std::to_string(m->face_count()) + " faces",
                3));
        }
        const auto file = std::filesystem::path(a.images) /
                          (std::filesystem::path(a.original).stem().string() + "-roundtrip.png");
        if (const Status s = write_png(side_by_side(pics), file); !s) return fail(s.error(), true);
        std::cout << "\nimages (original | decoded | uniform | adaptive): " << file.string()
                  << "\n";
    }
    return kExitOk;
}

}  // namespace meshpost::cli
