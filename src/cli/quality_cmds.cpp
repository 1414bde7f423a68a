// SPDX-License-Identifier: Apache-2.0
// Registration of the quality subcommands (compare, render, roundtrip, quality-check)
// with CLI11.
#include "cli/quality_cmds.h"

#include <CLI/CLI.hpp>

#include "cli/options.h"

namespace meshpost::cli {

struct QualityCommands {
    CLI::App* compare = nullptr;
    CLI::App* render = nullptr;
    CLI::App* roundtrip = nullptr;
    CLI::App* check = nullptr;
    CompareArgs compare_args;
    CheckArgs check_args;
    RenderArgs render_args;
    RoundtripArgs roundtrip_args;
};

std::shared_ptr<QualityCommands> add_quality_commands(CLI::App& app) {
    auto q = std::make_shared<QualityCommands>();

    CompareArgs& c = q->compare_args;
    q->compare = app.add_subcommand("compare",
                                    "Surface distance between two meshes: Hausdorff, mean, RMS "
                                    "(both directions), normal deviation");
    q->compare
        ->add_option(
            "a", c.a,
            "Reference mesh (its bounding-box diagonal is the unit of the relative values)")
        ->required();
    q->compare->add_option("b", c.b, "Mesh compared with it")->required();
    q->compare
        ->add_option("--samples", c.quality.samples,
                     "Area samples per direction (0 = clamp(10 x faces, 200000, 1000000))")
        ->default_val(0);
    q->compare->add_option("--seed", c.quality.seed, "Sampling seed")->default_val(1);
    q->compare->add_option("-j,--jobs", c.quality.threads, "Query threads, 0 = number of cores")
        ->default_val(0);
    q->compare->add_flag_callback(
        "--no-vertex-samples", [&c] { c.quality.sample_vertices = false; },
        "Do not add the vertices to the samples");
    q->compare->add_flag("--json", c.json, "JSON output");
    add_limit_options(*q->compare, c.read.limits);

    RenderArgs& r = q->render_args;
    q->render = app.add_subcommand(
        "render",
        "Picture of meshes (software rasterizer, PNG or JPEG): one panel per input, side by "
        "side, all with the camera that makes the first input fill its panel. Of the "
        "materials only the base colour and its texture are drawn (with glTF "
        "KHR_texture_transform or VRML/X3D TextureTransform); normal, metallic-roughness, "
        "occlusion and emissive maps are not");
    q->render->add_option("inputs", r.inputs, "Input files")->required();
    q->render->add_option("-o,--output", r.output, "Output picture: .png, .jpg or .jpeg")
        ->required();
    q->render->add_option("--label", r.labels,
                          "Label above a panel (repeat, one per input; \\n breaks a line; "
                          "printable ASCII, other characters are drawn as '?')");
    q->render->add_option("--title", r.title, "A line above the panels");
    q->render->add_flag("--wireframe", r.render.wireframe, "Draw the triangle edges");
    q->render->add_flag_callback(
        "--flat", [&r] { r.render.smooth = false; }, "Flat shading (one normal per face)");
    q->render
        ->add_option("--crease-angle", r.render.crease_angle_deg,
                     "Smooth shading: faces meeting at more than this (degrees) are not smoothed")
        ->default_val(r.render.crease_angle_deg);
    q->render
        ->add_option_function<std::string>(
            "--view",
            [&r](const std::string& s) {
                const auto v = parse_number_list(s, ',', "--view");
                if (v.size() != 3) throw CLI::ValidationError("--view", "expects x,y,z");
                r.render.view = {v[0], v[1], v[2]};
                if (std::abs(v[0]) < 1e-9 && std::abs(v[2]) < 1e-9) r.render.up = {0, 0, -1};
            },
            "Direction from the model towards the camera")
        ->type_name("X,Y,Z")
        ->default_str("0,0,1");
    q->render
        ->add_option_function<std::string>(
            "--size",
            [&r](const std::string& s) {
                const auto v = parse_number_list(s, 'x', "--size");
                if (v.size() != 2 || v[0] < 1 || v[1] < 1 || v[0] > 16384 || v[1] > 16384)
                    throw CLI::ValidationError("--size", "expects WxH, each 1..16384");
                r.render.width = static_cast<std::uint32_t>(v[0]);
                r.render.height = static_cast<std::uint32_t>(v[1]);
            },
            "Size of each panel, one per input side by side (N inputs make a picture N x W "
            "wide, plus the gaps; labels and --title add rows above)")
        ->type_name("WxH")
        ->default_str("800x600");

    add_limit_options(*q->render, r.read.limits);

    RoundtripArgs& t = q->roundtrip_args;
    q->roundtrip = app.add_subcommand("roundtrip",
                                      "Simplify, Draco-compress, decode, refine (uniform and "
                                      "adaptive), compare with the original");
    q->roundtrip->add_option("original", t.original, "The original mesh")->required();
    q->roundtrip->add_option("--ratio", t.ratio, "Simplify to faces/R faces")->default_val(20);
    q->roundtrip->add_option("--faces", t.faces, "Simplify to this many faces (overrides --ratio)");
    q->roundtrip->add_option("--qp", t.qp, "Draco position quantization bits (0 = no Draco step)")
        ->default_val(t.qp)
        ->check(CLI::Range(0, 30));
    q->roundtrip
        ->add_option_function<std::string>(
            "-t,--thresholds",
            [&t](const std::string& s) {
                t.thresholds = parse_number_list(s, ',', "--thresholds");
                if (const auto bad = check_thresholds(t.thresholds, 0))
                    throw CLI::ValidationError(*bad);
            },
            "Adaptive flatness thresholds per level")
        ->default_str("0.75,0.85,0.90");
    q->roundtrip->add_option("-l,--levels", t.levels, "Subdivision levels")
        ->default_val(t.levels)
        ->check(CLI::Range(1, 6));
    q->roundtrip
        ->add_option("--max-output-faces", t.max_output_faces,
                     "Limit on faces a refinement level may produce")
        ->default_val(t.max_output_faces);
    q->roundtrip->add_option("--markdown", t.markdown, "Write the table as Markdown");
    q->roundtrip->add_option("--json", t.json, "Write the table as JSON");
    q->roundtrip->add_flag("--sweep", t.sweep,
                           "Also run a range of thresholds (error against face count)");
    q->roundtrip->add_option("--plot", t.plot,
                             "With --sweep: SVG plot of error against face count");
    q->roundtrip->add_option("--images", t.images,
                             "Write original | simplified | uniform | adaptive PNGs here");
    q->roundtrip->add_option("--decoded", t.decoded,
                             "Write the decoded mesh (what the refiners get) to this file; .drc "
                             "gets the Draco bytes as encoded");
    q->roundtrip->add_flag("--decode-only", t.decode_only,
                           "Stop after simplify + Draco (with --decoded): no refinement, no "
                           "comparison");
    q->roundtrip
        ->add_option("--samples", t.samples, "Compare samples per direction (0 = automatic)")
        ->default_val(0);
    q->roundtrip
        ->add_option("--max-normal-deviation", t.max_normal_deviation_deg,
                     "Simplify: refuse collapses that turn a face more (degrees, 0 = off)")
        ->default_val(t.max_normal_deviation_deg);
    q->roundtrip
        ->add_option(
            "--aspect", t.min_aspect_ratio,
            "Simplify: refuse collapses that leave slivers above this aspect ratio (0 = off)")
        ->default_val(t.min_aspect_ratio);
    q->roundtrip
        ->add_option_function<std::string>(
            "--view",
            [&t](const std::string& s) {
                const auto v = parse_number_list(s, ',', "--view");
                if (v.size() != 3) throw CLI::ValidationError("--view", "expects x,y,z");
                t.view = {v[0], v[1], v[2]};
            },
            "With --images: direction from the model towards the camera")
        ->type_name("X,Y,Z")
        ->default_str("0,0,1");

    add_limit_options(*q->roundtrip, t.read.limits);

    CheckArgs& k = q->check_args;
    q->check = app.add_subcommand(
        "quality-check",
        "How a refined scene keeps a hard-surface input: distance, normal deviation, part "
        "bounding-box growth, hard edges kept, texture sliding, flatness of flat faces");
    q->check->add_option("input", k.input, "The input as given to meshpost refine")->required();
    q->check->add_option("refined", k.refined, "Its refinement (the same parts)")->required();
    q->check
        ->add_option("--seam-angle", k.options.seam_angle_deg,
                     "An edge is hard where its faces' normals differ by more (degrees)")
        ->default_val(k.options.seam_angle_deg);
    q->check
        ->add_option("--crease-angle", k.options.crease_angle_deg,
                     "In parts without normals: an edge is hard above this dihedral angle")
        ->default_val(k.options.crease_angle_deg);
    q->check
        ->add_option("--crease-tolerance", k.options.crease_tolerance,
                     "A hard edge is kept where a refined one passes this close (x diagonal)")
        ->default_val(k.options.crease_tolerance);
    q->check->add_option("--uv-samples", k.options.uv_samples, "Samples for the texture check")
        ->default_val(k.options.uv_samples);
    q->check
        ->add_option("--samples", k.options.distance.samples,
                     "Compare samples per direction (0 = automatic)")
        ->default_val(0);
    q->check->add_flag("--json", k.json, "JSON output");
    add_limit_options(*q->check, k.read.limits);
    return q;
}

std::optional<int> run_quality_commands(const QualityCommands& q) {
    if (*q.compare) return run_compare(q.compare_args);
    if (*q.render) return run_render(q.render_args);
    if (*q.roundtrip) return run_roundtrip(q.roundtrip_args);
    if (*q.check) return run_quality_check(q.check_args);
    return std::nullopt;
}

}  // namespace meshpost::cli
