// SPDX-License-Identifier: Apache-2.0
// Argument parsing (CLI11) for the meshpost tool. GNU-style long options; unknown
// options, commands and format names are usage errors (exit 2). The work itself is
// in job.cpp (one file) and batch.cpp (many).
#include "cli/cli.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>
#include <utility>

#include "cli/formats.h"
#include "cli/inputs.h"
#include "cli/options.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"
#include "cli/version_info.h"

namespace meshpost::cli {

void add_limit_options(CLI::App& cmd, Limits& l) {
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
}

namespace {

void add_io_options(CLI::App& cmd, JobOptions& o) {
    cmd.add_option("inputs", o.inputs,
                   "Input files, directories (searched recursively), @list files, or - for stdin")
        ->required()
        ->type_name("INPUT");
    cmd.add_option("-o,--output", o.output,
                   "Output file (format from its extension), or - for stdout (give --format)");
    cmd.add_option("--out-dir", o.out_dir,
                   "Write one output per input into this directory, mirroring the paths below "
                   "each directory argument");
    cmd.add_option("--to", o.to, "Output format with --out-dir: " + known_format_list())
        ->type_name("FORMAT");
    cmd.add_option("--format", o.format,
                   "Output format, overriding the extension (needed for -o -)")
        ->type_name("FORMAT");
    cmd.add_option("--input-format", o.input_format, "Input format, overriding detection")
        ->type_name("FORMAT");
    cmd.add_flag("--overwrite", o.overwrite,
                 "Allow an output path that is one of the inputs (replaced atomically)");
    cmd.add_option("-j,--jobs", o.jobs,
                   "Files (or shapes) processed in parallel; 0 = number of cores")
        ->default_val(0);
    cmd.add_option_function<std::string>(
           "--shard",
           [&o](const std::string& s) {
               if (s == "auto" || s.rfind("auto/", 0) == 0) {
                   o.shard_auto = true;
                   if (s.size() > 5) {
                       unsigned n = 0;
                       std::istringstream in(s.substr(5));
                       if (!(in >> n) || n == 0 || !in.eof())
                           throw CLI::ValidationError("--shard", "expects auto or auto/N, N > 0");
                       o.shard_auto_count = n;
                   }
                   return;
               }
               unsigned i = 0, n = 0;
               char slash = 0;
               std::istringstream in(s);
               if (!(in >> i >> slash >> n) || slash != '/' || n == 0 || i >= n || !in.eof())
                   throw CLI::ValidationError("--shard", "expects I/N with 0 <= I < N, e.g. 2/8");
               o.shard_index = i;
               o.shard_count = n;
           },
           "Process only inputs whose position k (0-based, after expansion) has k % N == I; "
           "auto[/N] takes I (and N) from the job array: SLURM_ARRAY_TASK_ID/COUNT, "
           "JOB_COMPLETION_INDEX or AWS_BATCH_JOB_ARRAY_INDEX (these two need auto/N)")
        ->type_name("I/N|auto[/N]");
    cmd.add_flag("-v,--verbose", o.verbosity, "Per-shape and per-level detail (repeat for more)");
    cmd.add_flag_callback(
        "-q,--quiet", [&o] { o.verbosity = -1; }, "No summary line");
    cmd.add_option("--report", o.report,
                   "Write a JSON report (schema: docs/report-schema.json); - for stdout")
        ->type_name("FILE");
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
            "");
    add_limit_options(cmd, o.read_options.limits);
    WriteOptions& w = o.write_options;
    cmd.add_flag("--draco", w.draco, "Draco-compress glTF/GLB output (KHR_draco_mesh_compression)");
    cmd.add_flag_callback(
        "--no-normals", [&w] { w.add_normals = false; },
        "glTF/GLB output: do not compute NORMAL for triangle meshes that have none");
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
        ->default_str("0.75 (with --paper: 0.75,0.85,0.90)");
    cmd.add_flag("--uniform", r.uniform,
                 "Split every edge with the plain modified butterfly (1->4 per level): no feature "
                 "rules, no tension unless --tension or --sharp is given, linear texture "
                 "coordinates unless --attr-interp is given");
    cmd.add_flag_callback(
        "--paper",
        [&r] {
            r.rules = RefineRules::Paper;
            r.thresholds = RefineOptions::paper().thresholds;
        },
        "The paper's rules exactly as the specification gives them (docs/algorithm.md, "
        "appendix; Cheang et al. 2000: no feature "
        "rules, linear texture coordinates unless --attr-interp is given)");
    cmd.add_option_function<double>(
           "--feature-angle",
           [&r](double deg) {
               r.feature_angle = float(deg * M_PI / 180.0);
               r.feature_angle_from_shape = false;
           },
           "Default rules: dihedral angle in degrees above which an edge is a crease, and "
           "turning angle above which a crease or boundary vertex is a corner (default: each "
           "shape's creaseAngle, else 50; given, it applies to every shape)")
        ->check(CLI::Range(0.0, 180.0));
    cmd.add_option("--offset-slack", r.offset_slack,
                   "Default rules: a new point stays within this many times the sagitta of the "
                   "circular arc over its edge from the edge midpoint")
        ->default_val(r.offset_slack)
        ->check(CLI::NonNegativeNumber);
    cmd.add_option("--error-slack", r.error_slack,
                   "Default rules: where the input's quantization step is known (Draco), a new "
                   "point also stays within this many steps of its edge midpoint (negative: "
                   "no such bound)")
        ->default_val(r.error_slack);
    cmd.add_option("--source-error", r.source_error,
                   "Default rules: how far (RMS, mesh units) the input lies from the surface it "
                   "was simplified from; at least a quarter of its quantization step (of a "
                   "14-bit grid over its bounding box when the step is unknown) selects the "
                   "decimated schedule (docs/algorithm.md 3c). 0 (the default): what the file "
                   "says (meshpost roundtrip records it in its .drc output), else unknown; "
                   "negative: ignore what the file says")
        ->default_str("from the file");
    cmd.add_flag_callback(
        "--no-dilate", [&r] { r.dilate = false; }, "Do not mark the neighbours of rough edges");
    cmd.add_flag_callback(
        "--no-tension",
        [&r] {
            r.tension.enabled = false;
            r.tension_from_source = false;
        },
        "Turn the tension factor off");
    cmd.add_option("--tension", tension, "Tension parameters a,C,alpha")->default_str("0.2,0.8,5");
    cmd.add_flag_callback(
        "--sharp",
        [&r] {
            r.tension = Tension::sharp();
            r.tension_from_source = false;
        },
        "Sharp-feature preset (a=0.05, C=0.8, alpha=20)");
    cmd.add_option("-w,--butterfly-w", r.w, "10-point stencil parameter w")->default_val(0.0);
    cmd.add_flag("--stats", o.stats, "Print the per-level statistics table");
    cmd.add_flag_callback(
        "--keep-normals", [&r] { r.recompute_normals = false; },
        "Interpolate the input's normals instead of recomputing them");
    cmd.add_flag("--keep-creases", r.keep_creases,
                 "Also cut creases at --crease-angle (dihedral above it, or normal seams) and "
                 "always split them, with the boundary rule (the default rules already cut "
                 "creases at --feature-angle; this is for --paper and --uniform)");
    cmd.add_option_function<double>(
        "--crease-angle",
        [&r](double deg) {
            r.crease_angle = float(deg * M_PI / 180.0);
            r.crease_angle_from_shape = false;
        },
        "Crease angle in degrees for generated normals and --keep-creases (default: each "
        "shape's creaseAngle, else 180; given, it applies to every shape)");
    cmd.add_option("--attr-interp", r.attribute_interpolation,
                   "Texture coordinate and colour interpolation: linear, or butterfly (the "
                   "position's stencil inside a UV/colour chart, linear at seams)")
        ->transform(CLI::CheckedTransformer(
            std::map<std::string, AttributeInterpolation>{
                {"linear", AttributeInterpolation::Linear},
                {"butterfly", AttributeInterpolation::Butterfly}},
            CLI::ignore_case))
        ->default_str("butterfly");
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
        "(as the input says, e.g. Draco; off by default: docs/restore.md)");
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

namespace {

/// Options that contradict each other: an error naming both (never resolved
/// silently). Checked generically from what was given on the command line.
struct Conflict {
    const char* a;
    const char* b;
    const char* why;
};
constexpr Conflict kRefineConflicts[] = {
    {"--sharp", "--no-tension", "--sharp is a tension preset, --no-tension turns tension off"},
    {"--tension", "--no-tension", "--tension sets the tension, --no-tension turns it off"},
    {"--tension", "--sharp", "both set the tension parameters"},
    {"--uniform", "--thresholds", "--uniform splits every edge, so no threshold applies"},
    {"--uniform", "--no-dilate", "--uniform splits every edge, so there is nothing to dilate"},
    {"--paper", "--uniform",
     "--paper refines adaptively by the paper's schedule, --uniform splits every edge with the "
     "plain modified butterfly"},
    {"--uniform", "--feature-angle", "the feature rules never apply with --uniform"},
    {"--uniform", "--offset-slack", "the feature rules never apply with --uniform"},
    {"--uniform", "--error-slack", "the feature rules never apply with --uniform"},
    {"--paper", "--feature-angle", "--paper has no feature rules"},
    {"--paper", "--offset-slack", "--paper has no feature rules"},
    {"--paper", "--error-slack", "--paper has no feature rules"},
    {"--restore", "--no-restore", "one turns restoring on, the other off"},
    {"--no-restore", "--quantization", "--quantization implies --restore"},
    {"--no-restore", "--cell", "--cell implies --restore"},
};

std::optional<std::string> find_conflict(const CLI::App& cmd) {
    for (const Conflict& c : kRefineConflicts) {
        const CLI::Option* a = cmd.get_option_no_throw(c.a);
        const CLI::Option* b = cmd.get_option_no_throw(c.b);
        if (a && b && a->count() > 0 && b->count() > 0)
            return std::string(c.a) + " and " + c.b + " contradict each other (" + c.why +
                   "): give one of them";
    }
    return std::nullopt;
}

// The option of `cmd` that `name` is a typo of: names compared without their
// dashes, at most a quarter of the letters wrong (so "-q" suggests nothing and
// "--version" not "--tension"); "" when none is that close.
std::string nearest_option(const std::string& name, const CLI::App& cmd) {
    const std::string bare = name.substr(name.find_first_not_of('-'));
    if (bare.size() < 2) return {};
    std::string best;
    std::size_t best_d = ~std::size_t{0};
    for (const CLI::Option* opt : cmd.get_options())
        for (const std::string& l : opt->get_lnames())
            if (const std::size_t d = edit_distance(bare, l); d < best_d)
                best_d = d, best = "--" + l;
    return best_d <= std::max<std::size_t>(1, bare.size() / 4) ? best : std::string{};
}

// The first argument left over that looks like an option ("--hlep"), as an error
// with the command's closest option name; negative numbers are values, not options.
std::optional<std::string> unknown_option(const CLI::App& cmd) {
    for (const std::string& arg : cmd.remaining()) {
        if (arg.size() < 2 || arg[0] != '-') continue;
        const char c = arg[1];
        if ((c >= '0' && c <= '9') || c == '.') continue;
        const std::string name = arg.substr(0, arg.find('='));
        std::string m = "unknown option '" + name + "' for meshpost " + cmd.get_name();
        if (name == "--version" || name == "-V")
            return m + " (--version is meshpost's own: meshpost --version)";
        if (const std::string near = nearest_option(name, cmd); !near.empty())
            m += " (did you mean '" + near + "'?)";
        return m;
    }
    return std::nullopt;
}

// CLI11 shows a range check as "INT:INT in [1 - 30]" and a sign check as
// "FLOAT:NONNEGATIVE": the help shows the type alone and says the range in words
// at the end of the description ("(1 to 30)", "(>= 0)").
void tidy_checks(CLI::App& cmd) {
    for (CLI::Option* opt : cmd.get_options()) {
        CLI::Validator* v = nullptr;
        try {
            v = opt->get_validator(0);
        } catch (const CLI::OptionNotFound&) {
            continue;
        }
        if (v == nullptr) continue;
        const std::string d = v->get_description();
        std::string words;
        if (const auto in = d.find(" in ["); in != std::string::npos && d.back() == ']') {
            const std::string range = d.substr(in + 5, d.size() - in - 6);
            if (const auto dash = range.find(" - "); dash != std::string::npos)
                words = "(" + range.substr(0, dash) + " to " + range.substr(dash + 3) + ")";
        } else if (d == "NONNEGATIVE") {
            words = "(>= 0)";
        } else if (d == "POSITIVE") {
            words = "(> 0)";
        }
        if (words.empty()) continue;
        v->description("");
        const std::string text = opt->get_description();
        opt->description(text.empty() ? words : text + " " + words);
    }
    for (CLI::App* sub : cmd.get_subcommands([](const CLI::App*) { return true; }))
        tidy_checks(*sub);
}

// CLI11's help shows a CheckedTransformer as "ENUM:value in {a->,b->} OR {,}"; the
// options keep their checks, the help shows {a,b}.
void tidy_help(CLI::App& cmd) {
    if (CLI::Option* opt = cmd.get_option_no_throw("--attr-interp")) {
        opt->type_name("{linear,butterfly}");
        if (CLI::Validator* v = opt->get_validator()) v->description("");
    }
}

// "Check foo value in {butterfly->,linear->} OR {, }=linear" -> "'foo' is not one of
// butterfly, linear".
std::string tidy_message(std::string m) {
    const auto check = m.find("Check ");
    const auto in = m.find(" value in {");
    if (check != std::string::npos && in != std::string::npos && in > check &&
        m.find("->", in) != std::string::npos) {
        const std::string value = m.substr(check + 6, in - check - 6);
        std::string names;
        std::size_t p = in + 11;
        while (p < m.size() && m[p] != '}') {
            const auto arrow = m.find("->", p);
            if (arrow == std::string::npos) break;
            if (!names.empty()) names += ", ";
            names += m.substr(p, arrow - p);
            p = m.find_first_of(",}", arrow);
            if (p == std::string::npos || m[p] == '}') break;
            ++p;
        }
        m = m.substr(0, check) + "'" + value + "' is not one of " + names;
    }
    // "--jobs: At Most 1 required but received 2" -> "--jobs is given 2 times ...".
    if (const auto at = m.find(": At Most 1 required but received "); at != std::string::npos)
        m = m.substr(0, at) + " is given " + m.substr(at + 34) + " times; give it once";
    // "--levels: Value two not in range 0 to 8" -> "--levels: 'two' is not a number
    // from 0 to 8"; "0.000000" -> "0".
    if (const auto at = m.find(": Value "); at != std::string::npos) {
        const auto range = m.find(" not in range ", at);
        const auto to = range == std::string::npos ? range : m.find(" to ", range + 14);
        if (to != std::string::npos) {
            auto trim = [](std::string n) {
                if (n.find('.') != std::string::npos) {
                    while (!n.empty() && n.back() == '0') n.pop_back();
                    if (!n.empty() && n.back() == '.') n.pop_back();
                }
                return n;
            };
            m = m.substr(0, at) + ": '" + m.substr(at + 8, range - at - 8) +
                "' is not a number from " + trim(m.substr(range + 14, to - range - 14)) + " to " +
                trim(m.substr(to + 4));
        }
    }
    // "Could not convert: --jobs = -1" -> "--jobs: '-1' is not a valid value".
    if (m.rfind("Could not convert: ", 0) == 0) {
        const auto eq = m.find(" = ");
        if (eq != std::string::npos)
            m = m.substr(19, eq - 19) + ": '" + m.substr(eq + 3) + "' is not a valid value";
    }
    if (m == "inputs is required")
        m = "no input given (a file, a directory, an @list file, or - for standard input)";
    // The other positional arguments, by what they are rather than their names.
    static const std::pair<const char*, const char*> kPositional[] = {
        {"a is required", "no meshes given: compare takes A (the reference) and B"},
        {"b is required", "one mesh given: compare takes A (the reference) and B"},
        {"input is required", "no input given (a file, or - for standard input)"},
        {"original is required", "no original mesh given"},
        {"refined is required", "no refined file given: quality-check takes INPUT and REFINED"},
    };
    for (const auto& [cli11, ours] : kPositional)
        if (m == cli11) m = ours;
    return m;
}

int usage_error(const std::string& message, const std::string& command) {
    std::cerr << "meshpost: error: " << message << "\nRun 'meshpost " << command
              << (command.empty() ? "" : " ") << "--help' for the options.\n";
    return kExitUsage;
}

void print_formats(std::ostream& os) {
    os << "Formats (read and written; gzip layers are read from any name and written for "
          ".gz, .wrz, .x3dz, .x3dvz):\n";
    for (const FormatName& n : format_names()) {
        if (!n.what) break;
        char line[160];
        std::snprintf(line, sizeof line, "  %-6s %s\n", n.name, n.what);
        os << line;
    }
    os << "Aliases: vrml, vrml97 (wrl); wrl.gz, x3d.gz, x3dv.gz, obj.gz, ply.gz, off.gz, "
          "stl.gz (gzip).\nPoint clouds (meshes without faces) are described by 'meshpost "
          "info' and not read by the other commands.\n";
}

}  // namespace

int run(int argc, char** argv) {
    CLI::App app{
        "meshpost: decode a compressed mesh, refine it with adaptive modified butterfly "
        "subdivision, and re-emit it.\nExit codes: 0 done, 1 input unreadable, 2 usage, "
        "3 unsupported content, 4 output not written, 5 limit hit, 6 refused by --strict, 70 "
        "internal error, 130/143 "
        "interrupted "
        "(SIGINT/SIGTERM).",
        "meshpost"};
    app.set_version_flag("-V,--version", version_text());
    app.require_subcommand(1);
    app.footer(
        "Run 'meshpost help COMMAND' or 'meshpost COMMAND --help' for a command's options; "
        "'meshpost formats' for the formats. The manual: man meshpost.");

    JobOptions refine_opts, convert_opts;
    std::string thresholds, tension;
    CLI::App* refine_cmd = app.add_subcommand("refine", "Decode, refine, encode");
    add_io_options(*refine_cmd, refine_opts);
    add_refine_options(*refine_cmd, refine_opts, thresholds, tension);
    add_restore_options(*refine_cmd, refine_opts);
    tidy_help(*refine_cmd);

    CLI::App* convert_cmd = app.add_subcommand("convert", "Decode and re-encode, no refinement");
    add_io_options(*convert_cmd, convert_opts);
    convert_opts.refine = false;

    std::string info_input;
    bool info_json = false;
    double info_threshold = 0.75;
    ReadOptions info_read;
    CLI::App* info_cmd = app.add_subcommand("info", "What is in a file");
    info_cmd->add_option("input", info_input, "Input file or -")->required()->type_name("INPUT");
    info_cmd->add_flag("--json", info_json, "JSON output");
    info_cmd->add_option("--threshold", info_threshold, "Flatness threshold for the histogram")
        ->default_val(0.75);
    add_limit_options(*info_cmd, info_read.limits);

    // compare, render, roundtrip (cli/quality_cmds.cpp)
    const auto quality_cmds = add_quality_commands(app);

    CLI::App* formats_cmd = app.add_subcommand("formats", "List the formats read and written");
    CLI::App* help_cmd = app.add_subcommand("help", "Usage, or a command's options");
    std::string help_topic;
    help_cmd->add_option("command", help_topic, "The command");
    CLI::App* version_cmd = app.add_subcommand("version", "Versions of meshpost and its libraries");

    std::vector<std::string> commands;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
        commands.push_back(sub->get_name());
    auto unknown_command = [&](const std::string& name) {
        std::string m = "unknown command '" + name + "'";
        if (const std::string near = did_you_mean(name, commands); !near.empty())
            m += " (did you mean '" + near + "'?)";
        std::string list;
        for (const std::string& c : commands) list += (list.empty() ? "" : ", ") + c;
        return usage_error(m + "; commands: " + list, "");
    };
    tidy_checks(app);
    // Before parsing: afterwards CLI11's help() describes the command parsed.
    const std::string usage = app.help();
    if (argc < 2) {
        std::cerr << usage;
        return kExitUsage;
    }
    if (const std::string first = argv[1];
        !first.empty() && first[0] != '-' &&
        std::find(commands.begin(), commands.end(), first) == commands.end())
        return unknown_command(first);
    if (const std::string first = argv[1];
        first.size() > 1 && first[0] == '-' && app.get_option_no_throw(first) == nullptr) {
        // "meshpost --versoin": not "a subcommand is required".
        std::string m = "unknown option '" + first + "'";
        if (const std::string near = nearest_option(first, app); !near.empty())
            m += " (did you mean '" + near + "'?)";
        return usage_error(m + "; a command comes first: meshpost COMMAND [options]", "");
    }

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e) == 0 ? kExitOk : kExitUsage;
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e) == 0 ? kExitOk : kExitUsage;
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e) == 0 ? kExitOk : kExitUsage;
    } catch (const CLI::ParseError& e) {
        std::string command;
        for (const CLI::App* sub : app.get_subcommands()) command = sub->get_name();
        std::string message = e.what();
        // An option the command does not know, whatever else is wrong: named first,
        // with the closest option it has (CLI11 reports a missing input before it).
        for (CLI::App* sub : app.get_subcommands())
            if (const auto u = unknown_option(*sub)) return usage_error(*u, command);
        if (dynamic_cast<const CLI::ExtrasError*>(&e)) {
            // CLI11 lists them in reverse; name them in the order given.
            std::vector<std::string> rest;
            for (const CLI::App* sub : app.get_subcommands())
                for (const std::string& s : sub->remaining()) rest.push_back(s);
            if (rest.empty()) rest = app.remaining();
            message = rest.size() == 1 ? "unexpected argument:" : "unexpected arguments:";
            for (const std::string& s : rest) message += " " + s;
        }
        return usage_error(tidy_message(message), command);
    }
    try {
        if (*help_cmd) {
            if (help_topic.empty()) {
                std::cout << usage;
                return kExitOk;
            }
            if (std::find(commands.begin(), commands.end(), help_topic) == commands.end())
                return unknown_command(help_topic);
            std::cout << app.get_subcommand(help_topic)->help("meshpost");
            return kExitOk;
        }
        if (*version_cmd) {
            std::cout << version_text() << "\n";
            return kExitOk;
        }
        if (*formats_cmd) {
            print_formats(std::cout);
            return kExitOk;
        }
        if (*info_cmd) return run_info(info_input, info_read, info_json, info_threshold);
        if (const auto rc = run_quality_commands(*quality_cmds)) return *rc;
        JobOptions& o = *refine_cmd ? refine_opts : convert_opts;
        const std::string command = *refine_cmd ? "refine" : "convert";
        if (*refine_cmd) {
            if (const auto c = find_conflict(*refine_cmd)) return usage_error(*c, command);
            // --uniform is the plain modified butterfly; it and --paper keep the
            // paper's (linear) texture coordinates and colours.
            RefineOptions& ro = o.refine_options;
            if (ro.uniform && tension.empty() && refine_cmd->count("--sharp") == 0)
                ro.tension = Tension::off();
            if ((ro.rules == RefineRules::Paper || ro.uniform) &&
                refine_cmd->count("--attr-interp") == 0)
                ro.attribute_interpolation = AttributeInterpolation::Linear;
            if (!thresholds.empty()) {
                o.refine_options.thresholds = parse_number_list(thresholds, ',', "--thresholds");
                o.refine_options.thresholds_from_source = false;
                if (const auto bad = check_thresholds(o.refine_options.thresholds, o.verbosity))
                    return usage_error(*bad, command);
                const auto& t = o.refine_options.thresholds;
                const auto levels = static_cast<std::size_t>(std::max(0, ro.levels));
                if (t.size() > levels && o.verbosity >= 0) {
                    // Level k uses the k-th value: the rest would be dropped silently.
                    std::ostringstream unused;
                    for (std::size_t i = levels; i < t.size(); ++i)
                        unused << (i == levels ? "" : ",") << t[i];
                    const std::size_t n = t.size() - levels;
                    std::cerr << "meshpost: warning: --thresholds has " << t.size()
                              << " values for " << levels << (levels == 1 ? " level" : " levels")
                              << " (--levels " << levels << "): the last " << n
                              << (n == 1 ? " value (" : " values (") << unused.str() << ") "
                              << (n == 1 ? "is" : "are") << " not used\n";
                }
            }
            if (!tension.empty()) {
                const auto t = parse_number_list(tension, ',', "--tension");
                if (t.size() != 3 || !(t[2] > 0))
                    throw CLI::ValidationError("--tension", "expects a,C,alpha with alpha > 0");
                o.refine_options.tension = Tension{true, t[0], t[1], t[2]};
                o.refine_options.tension_from_source = false;
            }
        }
        CLI::App& cmd = *refine_cmd ? *refine_cmd : *convert_cmd;
        for (const char* name : {"--qp", "--qn", "--qt", "--qc", "--qg", "--cl"})
            if (cmd.get_option(name)->count() > 0) o.quantization_given.push_back(name);
        for (const auto& [opt, value] : {std::pair{"--to", &o.to}, std::pair{"--format", &o.format},
                                         std::pair{"--input-format", &o.input_format}}) {
            const auto f = parse_format_option(*value, opt);
            if (!f) return usage_error(f.error().message, command);
        }
        if (!o.output.empty() && !o.out_dir.empty())
            return usage_error("give -o or --out-dir, not both", command);
        if (!o.to.empty() && o.out_dir.empty())
            return usage_error(
                "--to is for --out-dir; with -o the extension (or --format) "
                "decides",
                command);
        if (o.report == "-" && o.output == "-")
            return usage_error("--report - and -o - both want standard output", command);
        if (o.shard_auto) {
            auto s = shard_from_environment(o.shard_auto_count,
                                            [](const char* v) { return std::getenv(v); });
            if (!s) return usage_error(s.error().message, command);
            o.shard_index = s->index;
            o.shard_count = s->count;
        }
        for (int i = 0; i < argc; ++i) o.command_line += (i ? " " : "") + std::string(argv[i]);
        return run_jobs(o);
    } catch (const CLI::ParseError& e) {
        std::cerr << "meshpost: error: " << tidy_message(e.what()) << "\n";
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
