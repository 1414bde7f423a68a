// Argument parsing (CLI11) for the meshpost tool. GNU-style long options; unknown
// options are usage errors (exit 2). The work itself is in pipeline.cpp.
#include "cli/cli.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>

#include "cli/pipeline.h"
#include "cli/quality_cmds.h"
#include "meshpost/version.h"

namespace meshpost::cli {
namespace {

std::vector<double> parse_list(const std::string& s, const char* what) {
    std::vector<double> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) {
        try {
            std::size_t used = 0;
            out.push_back(std::stod(item, &used));
            if (used != item.size()) throw std::invalid_argument(item);
        } catch (const std::exception&) {
            throw CLI::ValidationError(what, "'" + item + "' is not a number");
        }
    }
    return out;
}

void add_io_options(CLI::App& cmd, JobOptions& o) {
    cmd.add_option("inputs", o.inputs,
                   "Input files, directories (searched recursively), @list files, or - for stdin")
        ->required();
    cmd.add_option("-o,--output", o.output,
                   "Output file (format from its extension), or - for stdout");
    cmd.add_option("--out-dir", o.out_dir, "Write one output per input into this directory");
    cmd.add_option(
        "--to", o.to,
        "Output format with --out-dir: glb, gltf, drc, wrl, x3d, x3dv, obj, ply, off, stl");
    cmd.add_option("--format", o.format,
                   "Output format, overriding the extension (needed for -o -)");
    cmd.add_option("--input-format", o.input_format, "Input format, overriding detection");
    cmd.add_option("-j,--jobs", o.jobs,
                   "Files (or shapes) processed in parallel; 0 = number of cores")
        ->default_val(0);
    cmd.add_option_function<std::string>(
           "--shard",
           [&o](const std::string& s) {
               unsigned i = 0, n = 0;
               char slash = 0;
               std::istringstream in(s);
               if (!(in >> i >> slash >> n) || slash != '/' || n == 0 || i >= n || !in.eof())
                   throw CLI::ValidationError("--shard", "expects I/N with 0 <= I < N, e.g. 2/8");
               o.shard_index = i;
               o.shard_count = n;
           },
           "Process only inputs whose position k (0-based, after expansion) has k % N == I")
        ->type_name("I/N");
    cmd.add_flag("-v,--verbose", o.verbosity, "Per-shape and per-level detail (repeat for more)");
    cmd.add_flag_callback(
        "-q,--quiet", [&o] { o.verbosity = -1; }, "No summary line");
    cmd.add_option("--report", o.report, "Write a JSON report (schema: docs/report-schema.json)");
    cmd.add_flag("--strict", o.strict, "Turn repairs and losses into errors");
    cmd.add_option("--weld", o.weld,
                   "Merge vertices within this distance (0: equal positions) whose per-vertex "
                   "attributes are equal; reported as a repair")
        ->type_name("EPS")
        ->check(
            [](const std::string& v) -> std::string {
                char* end = nullptr;
                const double d = std::strtod(v.c_str(), &end);
                if (end != v.c_str() && *end == '\0' && d >= 0 && std::isfinite(d)) return "";
                return "expects a distance >= 0, e.g. 0 or 1e-6";
            },
            "EPS >= 0");
    Limits& l = o.read_options.limits;
    cmd.add_option("--max-input-bytes", l.max_input_bytes, "Limit on input size")
        ->default_val(l.max_input_bytes);
    cmd.add_option("--max-inflated-bytes", l.max_inflated_bytes, "Limit on gzip-inflated size")
        ->default_val(l.max_inflated_bytes);
    cmd.add_option("--max-faces", l.max_faces, "Limit on faces per input mesh")
        ->default_val(l.max_faces);
    cmd.add_option("--max-vertices", l.max_vertices, "Limit on vertices per input mesh")
        ->default_val(l.max_vertices);
    cmd.add_option("--max-depth", l.max_depth, "Limit on node nesting depth")
        ->default_val(l.max_depth);
    cmd.add_option("--max-decode-memory", l.max_decode_memory,
                   "Memory budget (bytes) of the child process that decodes Draco data")
        ->default_val(l.max_decode_memory);
    cmd.add_option("--max-decode-seconds", l.max_decode_seconds,
                   "CPU-time budget of the child process that decodes Draco data")
        ->default_val(l.max_decode_seconds);
    cmd.add_flag_callback(
        "--no-decode-isolation", [&l] { l.isolate_decoders = false; },
        "Decode Draco data in this process, without the budget (trusted inputs only)");
    WriteOptions& w = o.write_options;
    cmd.add_flag("--draco", w.draco, "Draco-compress glTF/GLB output (KHR_draco_mesh_compression)");
    cmd.add_option("--qp,--quantize-position", w.draco_position_bits,
                   "Draco position quantization bits")
        ->default_val(w.draco_position_bits)
        ->check(CLI::Range(1, 30));
    cmd.add_option("--qn,--quantize-normal", w.draco_normal_bits, "Draco normal quantization bits")
        ->default_val(w.draco_normal_bits)
        ->check(CLI::Range(1, 30));
    cmd.add_option("--qt,--quantize-texcoord", w.draco_texcoord_bits,
                   "Draco texture coordinate bits")
        ->default_val(w.draco_texcoord_bits)
        ->check(CLI::Range(1, 30));
    cmd.add_option("--qc,--quantize-color", w.draco_color_bits, "Draco colour quantization bits")
        ->default_val(w.draco_color_bits)
        ->check(CLI::Range(1, 30));
    cmd.add_option("--qg,--quantize-generic", w.draco_generic_bits, "Draco generic attribute bits")
        ->default_val(w.draco_generic_bits)
        ->check(CLI::Range(1, 30));
    cmd.add_option("--cl,--compression-level", w.draco_compression_level,
                   "Draco compression level 0-10")
        ->default_val(w.draco_compression_level)
        ->check(CLI::Range(0, 10));
}

void add_refine_options(CLI::App& cmd, JobOptions& o, std::string& thresholds,
                        std::string& tension) {
    RefineOptions& r = o.refine_options;
    cmd.add_option("-l,--levels", r.levels, "Subdivision levels")
        ->default_val(2)
        ->check(CLI::Range(0, 8));
    cmd.add_option(
           "-t,--thresholds", thresholds,
           "Flatness thresholds per level, comma-separated (an edge with n1.n2 > t is not split)")
        ->default_str("0.75,0.85,0.90");
    cmd.add_flag("--uniform", r.uniform, "Split every edge (plain modified butterfly, 1->4)");
    cmd.add_flag_callback(
        "--no-dilate", [&r] { r.dilate = false; }, "Do not mark the neighbours of rough edges");
    cmd.add_flag_callback(
        "--no-tension", [&r] { r.tension.enabled = false; }, "Turn the tension factor off");
    cmd.add_option("--tension", tension, "Tension parameters a,C,alpha")->default_str("0.2,0.8,5");
    cmd.add_flag_callback(
        "--sharp", [&r] { r.tension = Tension::sharp(); },
        "Sharp-feature preset (a=0.05, C=0.8, alpha=20)");
    cmd.add_option("-w,--butterfly-w", r.w, "10-point stencil parameter w")->default_val(0.0);
    cmd.add_flag("--stats", o.stats, "Print the per-level statistics table");
    cmd.add_flag_callback(
        "--keep-normals", [&r] { r.recompute_normals = false; },
        "Interpolate the input's normals instead of recomputing them");
    cmd.add_flag("--keep-creases", r.keep_creases,
                 "Refine crease edges (dihedral above --crease-angle, or normal seams) with the "
                 "boundary rule");
    cmd.add_option_function<double>(
        "--crease-angle", [&r](double deg) { r.crease_angle = float(deg * M_PI / 180.0); },
        "Crease angle in degrees for generated normals and --keep-creases (default: the input's, "
        "else 180)");
    cmd.add_option("--attr-interp", r.attribute_interpolation,
                   "Texture coordinate and colour interpolation: linear, or butterfly (the "
                   "position's stencil inside a UV/colour chart, linear at seams)")
        ->transform(CLI::CheckedTransformer(
            std::map<std::string, AttributeInterpolation>{
                {"linear", AttributeInterpolation::Linear},
                {"butterfly", AttributeInterpolation::Butterfly}},
            CLI::ignore_case))
        ->default_str("linear");
    cmd.add_flag_callback(
        "--interpolate-tangents", [&r] { r.regenerate_tangents = false; },
        "Interpolate and renormalise the input's tangents instead of regenerating them from "
        "the refined normals and texture coordinates");
    cmd.add_option("--max-output-faces", r.max_output_faces, "Limit on faces a level may produce")
        ->default_val(r.max_output_faces);
}

// Issue 24: undo quantization before refinement (cli/restore_step.h).
void add_restore_options(CLI::App& cmd, JobOptions& o) {
    RestoreJob& r = o.restore;
    cmd.add_flag_callback(
        "--restore", [&r] { r.mode = RestoreJob::Mode::On; },
        "Move vertices toward a smooth surface inside their quantization cells before refining "
        "(default: on when the input says how it was quantized, e.g. Draco)");
    cmd.add_flag_callback(
        "--no-restore", [&r] { r.mode = RestoreJob::Mode::Off; }, "Do not restore");
    auto* bits = cmd.add_option("--quantization", r.bits,
                                "Positions were quantized to BITS bits over their bounding box "
                                "(Draco's grid); implies --restore")
                     ->type_name("BITS")
                     ->check(CLI::Range(1, 30));
    cmd.add_option("--cell", r.cell,
                   "Positions are exact to +-SIZE/2 per axis (quantization cells of SIZE); "
                   "implies --restore")
        ->type_name("SIZE")
        ->check(CLI::PositiveNumber)
        ->excludes(bits);
}

}  // namespace

int run(int argc, char** argv) {
    CLI::App app{
        "meshpost: decode a compressed mesh, refine it with adaptive modified butterfly "
        "subdivision, and re-emit it.\nExit codes: 0 done, 1 input unreadable, 2 usage, "
        "3 unsupported content, 4 output not written, 5 limit hit.",
        "meshpost"};
    app.set_version_flag("-V,--version", std::string("meshpost ") + kVersion);
    app.require_subcommand(1);

    JobOptions refine_opts, convert_opts;
    std::string thresholds, tension;
    CLI::App* refine_cmd = app.add_subcommand("refine", "Decode, refine, encode");
    add_io_options(*refine_cmd, refine_opts);
    add_refine_options(*refine_cmd, refine_opts, thresholds, tension);
    add_restore_options(*refine_cmd, refine_opts);

    CLI::App* convert_cmd = app.add_subcommand("convert", "Decode and re-encode, no refinement");
    add_io_options(*convert_cmd, convert_opts);
    convert_opts.refine = false;

    std::string info_input;
    bool info_json = false;
    double info_threshold = 0.75;
    ReadOptions info_read;
    CLI::App* info_cmd = app.add_subcommand("info", "What is in a file");
    info_cmd->add_option("input", info_input, "Input file or -")->required();
    info_cmd->add_flag("--json", info_json, "JSON output");
    info_cmd->add_option("--threshold", info_threshold, "Flatness threshold for the histogram")
        ->default_val(0.75);

    // compare, render, roundtrip (cli/quality_cmds.cpp)
    const auto quality_cmds = add_quality_commands(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return rc == 0 ? kExitOk : kExitUsage;
    }
    try {
        if (*info_cmd) return run_info(info_input, info_read, info_json, info_threshold);
        if (const auto rc = run_quality_commands(*quality_cmds)) return *rc;
        JobOptions& o = *refine_cmd ? refine_opts : convert_opts;
        if (*refine_cmd) {
            if (!thresholds.empty())
                o.refine_options.thresholds = parse_list(thresholds, "--thresholds");
            if (!tension.empty()) {
                const auto t = parse_list(tension, "--tension");
                if (t.size() != 3 || !(t[2] > 0))
                    throw CLI::ValidationError("--tension", "expects a,C,alpha with alpha > 0");
                o.refine_options.tension = Tension{true, t[0], t[1], t[2]};
            }
        }
        if (!o.output.empty() && !o.out_dir.empty()) {
            std::cerr << "meshpost: error: give -o or --out-dir, not both\n";
            return kExitUsage;
        }
        for (int i = 0; i < argc; ++i) o.command_line += (i ? " " : "") + std::string(argv[i]);
        return run_jobs(o);
    } catch (const CLI::ParseError& e) {
        std::cerr << "meshpost: error: " << e.what() << "\n";
        return kExitUsage;
    } catch (const std::bad_alloc&) {
        std::cerr << "meshpost: error[LIMIT]: out of memory\n";
        return kExitLimit;
    } catch (const std::exception& e) {
        std::cerr << "meshpost: internal error: " << e.what() << "\n";
        return kExitInternal;
    }
}

}  // namespace meshpost::cli
