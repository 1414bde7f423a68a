// The CLI pipeline: inputs -> (read, refine, write) per file -> summary/report.
#include "cli/pipeline.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <span>
#include <sstream>
#include <thread>
#include <type_traits>

#include "cli/cli.h"
#include "core/atomic_file.h"
#include "core/wire.h"
#include "core/worker_processes.h"
#include "meshpost/version.h"
#include "refine/connectivity.h"

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace meshpost::cli {

int exit_code_for(const Error& e, bool writing) {
    switch (e.code) {
        case ErrorCode::Io:
            return writing ? kExitOutput : kExitInput;
        case ErrorCode::Parse:
        case ErrorCode::InvalidMesh:
            return kExitInput;
        case ErrorCode::Unsupported:
            return kExitUnsupported;
        case ErrorCode::LimitExceeded:
            return kExitLimit;
        case ErrorCode::Usage:
            return kExitUsage;
        case ErrorCode::Internal:
            return kExitInternal;
    }
    return kExitInternal;
}

// A progress line on stderr (only when it is a terminal and the work lasts over a
// second): files in batch mode, refinement levels for a single file. Its thread
// starts with start(), or with the first count, so that it is not running while
// the file is decoded (decoders fork, see io/decode_guard.h).
class Progress {
public:
    Progress(std::size_t total, bool enabled, const char* unit)
        : total_(total), enabled_(enabled), unit_(unit) {}
    ~Progress() {
        {
            std::lock_guard<std::mutex> lock(m_);
            stop_ = true;
        }
        cv_.notify_all();
        if (thread_.joinable()) thread_.join();
        if (shown_) std::fputs("\r\033[K", stderr);
    }
    void start() {
        if (!enabled_ || thread_.joinable()) return;
        std::unique_lock<std::mutex> lock(m_);
        thread_ = std::thread([this] { loop(); });
        // Return once the thread is set up and waiting, not while it allocates.
        cv_.wait(lock, [this] { return running_; });
    }
    void tick() { ++done_; }
    void set_done(std::size_t n) {
        done_ = n;
        start();
    }
    void add_total(std::size_t n) {
        total_ += n;
        start();
    }

private:
    void loop() {
        std::unique_lock<std::mutex> lock(m_);
        running_ = true;
        cv_.notify_all();
        if (cv_.wait_for(lock, std::chrono::seconds(1), [this] { return stop_; })) return;
        while (!stop_) {
            const std::size_t d = done_, t = total_;
            const int width = 30;
            const int fill = t ? int(width * std::min(d, t) / t) : 0;
            std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu %s", fill, "##############################",
                         width - fill, "", d, t, unit_);
            std::fflush(stderr);
            shown_ = true;
            cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop_; });
        }
    }
    std::atomic<std::size_t> total_;
    bool enabled_;
    const char* unit_;
    std::atomic<std::size_t> done_{0};
    bool stop_ = false, shown_ = false, running_ = false;
    std::mutex m_;
    std::condition_variable cv_;
    std::thread thread_;
};

namespace {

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

json location_json(const SourceLocation& w) {
    json j = json::object();
    if (!w.file.empty()) j["file"] = w.file;
    if (w.line) j["line"] = w.line;
    if (w.column) j["column"] = w.column;
    if (w.has_byte_offset) j["byte_offset"] = w.byte_offset;
    return j;
}

Format parse_format(const std::string& s) {
    if (s.empty()) return Format::Auto;
    Format f = format_from_extension("x." + s);
    if (f == Format::Auto) f = format_from_extension(s);
    if (s == "vrml97") f = Format::Vrml;
    return f;
}

const char* extension_for(Format f) {
    switch (f) {
        case Format::Vrml:
            return "wrl";
        default:
            return to_string(f);
    }
}

// Inputs: files, directories (recursively, known extensions, sorted), @list files.
Result<std::vector<std::string>> expand_inputs(const std::vector<std::string>& args) {
    std::vector<std::string> out;
    for (const std::string& a : args) {
        if (a == "-") {
            out.push_back(a);
        } else if (a.size() > 1 && a[0] == '@') {
            std::ifstream in(a.substr(1));
            if (!in)
                return make_error(ErrorCode::Io, "cannot read the list file",
                                  SourceLocation{a.substr(1)});
            std::string line;
            while (std::getline(in, line)) {
                while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
                    line.pop_back();
                if (line.empty() || line[0] == '#') continue;
                out.push_back(line);
            }
        } else if (fs::is_directory(a)) {
            std::vector<std::string> found;
            std::error_code ec;
            for (auto it = fs::recursive_directory_iterator(a, ec);
                 !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
                if (it->is_regular_file() &&
                    format_from_extension(it->path().string()) != Format::Auto)
                    found.push_back(it->path().string());
            }
            std::sort(found.begin(), found.end());
            out.insert(out.end(), found.begin(), found.end());
        } else {
            out.push_back(a);
        }
    }
    return out;
}

struct FileResult {
    std::string input, output;
    bool ok = false;
    int exit_code = kExitOk;
    std::optional<Error> error;
    std::uint64_t input_bytes = 0, output_bytes = 0;
    std::size_t shapes = 0, faces_in = 0, faces_out = 0, vertices_in = 0, vertices_out = 0;
    double seconds = 0, read_seconds = 0, refine_seconds = 0, write_seconds = 0;
    std::vector<ShapeRefineReport> shape_reports;
    RestoreSummary restore;
    std::vector<std::string> shape_names;
    Diagnostics diagnostics;
    std::vector<std::uint8_t> stdout_bytes;  ///< for "-o -": written by the main thread
};

// A FileResult as bytes, for the trip back from a batch worker process.
std::vector<std::uint8_t> encode_result(const FileResult& r) {
    detail::ByteWriter w;
    w.str(r.input);
    w.str(r.output);
    w.u8(r.ok ? 1 : 0);
    w.u32(static_cast<std::uint32_t>(r.exit_code));
    w.u8(r.error ? 1 : 0);
    if (r.error) detail::write_error(w, *r.error);
    for (const std::uint64_t n :
         {r.input_bytes, r.output_bytes, std::uint64_t{r.shapes}, std::uint64_t{r.faces_in},
          std::uint64_t{r.faces_out}, std::uint64_t{r.vertices_in}, std::uint64_t{r.vertices_out}})
        w.u64(n);
    for (const double t : {r.seconds, r.read_seconds, r.refine_seconds, r.write_seconds}) w.f64(t);
    static_assert(std::is_trivially_copyable_v<RestoreSummary>);
    w.raw(&r.restore, sizeof r.restore);
    w.u64(r.shape_reports.size());
    for (const ShapeRefineReport& sr : r.shape_reports) {
        for (const std::size_t n :
             {sr.shape, sr.faces_in, sr.faces_out, sr.vertices_in, sr.vertices_out})
            w.u64(n);
        w.u8(sr.refined ? 1 : 0);
        static_assert(std::is_trivially_copyable_v<LevelStats>);
        w.vec(sr.stats.levels);
        detail::write_diagnostics(w, sr.stats.diagnostics);
    }
    w.u64(r.shape_names.size());
    for (const std::string& name : r.shape_names) w.str(name);
    detail::write_diagnostics(w, r.diagnostics);
    w.vec(r.stdout_bytes);
    return std::move(w.bytes());
}

bool decode_result(std::span<const std::uint8_t> bytes, FileResult& r) {
    detail::ByteReader rd(bytes);
    std::uint8_t ok = 0, has_error = 0;
    std::uint32_t exit_code = 0;
    if (!rd.str(r.input) || !rd.str(r.output) || !rd.u8(ok) || !rd.u32(exit_code) ||
        !rd.u8(has_error))
        return false;
    r.ok = ok != 0;
    r.exit_code = static_cast<int>(exit_code);
    if (has_error) {
        Error e;
        if (!detail::read_error(rd, e)) return false;
        r.error = std::move(e);
    }
    std::uint64_t n[7];
    for (std::uint64_t& v : n)
        if (!rd.u64(v)) return false;
    r.input_bytes = n[0];
    r.output_bytes = n[1];
    r.shapes = n[2];
    r.faces_in = n[3];
    r.faces_out = n[4];
    r.vertices_in = n[5];
    r.vertices_out = n[6];
    for (double* t : {&r.seconds, &r.read_seconds, &r.refine_seconds, &r.write_seconds})
        if (!rd.f64(*t)) return false;
    if (!rd.raw(&r.restore, sizeof r.restore)) return false;
    std::uint64_t reports = 0;
    if (!rd.u64(reports)) return false;
    for (std::uint64_t k = 0; k < reports; ++k) {
        ShapeRefineReport sr;
        std::uint64_t m[5];
        std::uint8_t refined = 0;
        for (std::uint64_t& v : m)
            if (!rd.u64(v)) return false;
        if (!rd.u8(refined) || !rd.vec(sr.stats.levels) ||
            !detail::read_diagnostics(rd, sr.stats.diagnostics))
            return false;
        sr.shape = m[0];
        sr.faces_in = m[1];
        sr.faces_out = m[2];
        sr.vertices_in = m[3];
        sr.vertices_out = m[4];
        sr.refined = refined != 0;
        r.shape_reports.push_back(std::move(sr));
    }
    std::uint64_t names = 0;
    if (!rd.u64(names)) return false;
    for (std::uint64_t k = 0; k < names; ++k) {
        std::string name;
        if (!rd.str(name)) return false;
        r.shape_names.push_back(std::move(name));
    }
    return detail::read_diagnostics(rd, r.diagnostics) && rd.vec(r.stdout_bytes) && rd.at_end();
}

FileResult process(const JobOptions& o, const std::string& input, const std::string& output,
                   unsigned shape_threads, Progress* level_progress) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    FileResult r;
    r.input = input;
    r.output = output;
    auto fail = [&](Error e, bool writing) {
        if (e.where.file.empty()) e.where.file = writing ? output : input;
        r.exit_code = exit_code_for(e, writing);
        r.error = std::move(e);
        r.seconds = std::chrono::duration<double>(clock::now() - t0).count();
        return r;
    };
    ReadOptions ro = o.read_options;
    ro.format = parse_format(o.input_format);
    Result<Decoded> decoded = [&]() -> Result<Decoded> {
        // "-" is stdin, streamed by read_scene (VRML/X3D classic shape by shape).
        if (input == "-") return read_scene(fs::path("-"), ro);
        std::error_code ec;
        const auto size = fs::file_size(input, ec);
        if (!ec) r.input_bytes = size;
        return read_scene(fs::path(input), ro);
    }();
    if (!decoded) return fail(std::move(decoded).error(), false);
    const auto t1 = clock::now();
    r.read_seconds = std::chrono::duration<double>(t1 - t0).count();
    Scene scene = std::move(decoded->scene);
    r.diagnostics = std::move(decoded->diagnostics);
    r.shapes = scene.shapes.size();
    for (const Shape& s : scene.shapes) {
        r.shape_names.push_back(s.name);
        if (s.mode == PrimitiveMode::Triangles) r.faces_in += s.mesh.face_count();
        r.vertices_in += s.mesh.vertex_count();
        if (s.mesh.face_count() > ro.limits.max_faces)
            return fail(
                make_error(ErrorCode::LimitExceeded,
                           "shape \"" + s.name + "\" has " + std::to_string(s.mesh.face_count()) +
                               " faces, over the limit of " + std::to_string(ro.limits.max_faces) +
                               " (raise it with --max-faces)"),
                false);
        if (s.mesh.vertex_count() > ro.limits.max_vertices)
            return fail(
                make_error(ErrorCode::LimitExceeded, "shape \"" + s.name + "\" has " +
                                                         std::to_string(s.mesh.vertex_count()) +
                                                         " vertices, over the limit of " +
                                                         std::to_string(ro.limits.max_vertices) +
                                                         " (raise it with --max-vertices)"),
                false);
    }
    if (o.weld) {
        for (Shape& s : scene.shapes) {
            if (s.mode != PrimitiveMode::Triangles) continue;
            auto w = weld_vertices(s.mesh, *o.weld);
            if (!w) return fail(std::move(w).error(), false);
            if (w->vertices_after == w->vertices_before) continue;
            char eps[32];
            std::snprintf(eps, sizeof eps, "%g", *o.weld);
            std::string what = std::string("--weld ") + eps + ": shape \"" + s.name +
                               "\": " + std::to_string(w->vertices_before) + " -> " +
                               std::to_string(w->vertices_after) + " vertices";
            if (w->faces_dropped > 0)
                what += ", " + std::to_string(w->faces_dropped) + " faces that collapsed dropped";
            r.diagnostics.push_back({Diagnostic::Kind::Repair, what, SourceLocation{input}});
        }
    }
    if (o.refine) {
        r.restore = restore_scene(scene, o.restore, input, r.diagnostics);
        RefineOptions ro_levels = o.refine_options;
        if (level_progress) {
            std::size_t triangle_shapes = 0;
            for (const Shape& s : scene.shapes)
                triangle_shapes += s.mode == PrimitiveMode::Triangles;
            level_progress->add_total(triangle_shapes * std::size_t(std::max(0, ro_levels.levels)));
            ro_levels.on_level = [level_progress](int) { level_progress->tick(); };
        }
        auto refined = refine(scene, ro_levels, shape_threads);
        if (!refined) return fail(std::move(refined).error(), false);
        scene = std::move(refined->scene);
        r.shape_reports = std::move(refined->shapes);
        for (auto& sr : r.shape_reports)
            for (auto& d : sr.stats.diagnostics) {
                if (d.where.file.empty()) d.where.file = input;
                r.diagnostics.push_back(d);
            }
    }
    const auto t2 = clock::now();
    r.refine_seconds = std::chrono::duration<double>(t2 - t1).count();
    for (const Shape& s : scene.shapes) {
        if (s.mode == PrimitiveMode::Triangles) r.faces_out += s.mesh.face_count();
        r.vertices_out += s.mesh.vertex_count();
    }
    if (o.strict) {
        for (const Diagnostic& d : r.diagnostics) {
            if (d.kind == Diagnostic::Kind::Note) continue;
            return fail(
                make_error(
                    d.kind == Diagnostic::Kind::Loss ? ErrorCode::Unsupported : ErrorCode::Parse,
                    std::string("--strict: ") + kind_name(d.kind) + ": " + d.message, d.where),
                false);
        }
    }
    WriteOptions wo = o.write_options;
    wo.format = parse_format(o.format);
    if (output == "-") {
        if (wo.format == Format::Auto) wo.format = parse_format(scene.source_format);
        Diagnostics wd;
        auto bytes = encode_scene(scene, wo, wd);
        if (!bytes) return fail(std::move(bytes).error(), true);
        r.output_bytes = bytes->size();
        r.stdout_bytes = std::move(bytes).value();
        r.diagnostics.insert(r.diagnostics.end(), wd.begin(), wd.end());
    } else {
        auto wd = write_scene(scene, fs::path(output), wo);
        if (!wd) return fail(std::move(wd).error(), true);
        r.diagnostics.insert(r.diagnostics.end(), wd->begin(), wd->end());
        std::error_code ec;
        const auto size = fs::file_size(output, ec);
        if (!ec) r.output_bytes = size;
    }
    if (o.strict) {
        for (const Diagnostic& d : r.diagnostics)
            if (d.kind == Diagnostic::Kind::Loss) {
                if (output != "-") fs::remove(output);
                return fail(
                    make_error(ErrorCode::Unsupported, "--strict: loss: " + d.message, d.where),
                    true);
            }
    }
    r.write_seconds = std::chrono::duration<double>(clock::now() - t2).count();
    r.ok = true;
    r.seconds = std::chrono::duration<double>(clock::now() - t0).count();
    return r;
}

std::string summary_line(const FileResult& r) {
    std::ostringstream s;
    auto part = [](std::uint64_t bytes, std::size_t shapes, std::size_t faces, bool with_shapes) {
        std::string t(1, '(');
        t += human_bytes(bytes);
        if (with_shapes) {
            t += ", ";
            t += std::to_string(shapes);
            t += shapes == 1 ? " shape" : " shapes";
        }
        t += ", ";
        t += human_count(faces);
        t += " faces)";
        return t;
    };
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.2f", r.seconds);
    s << r.input << " " << part(r.input_bytes, r.shapes, r.faces_in, true) << " \u2192 " << r.output
      << " " << part(r.output_bytes, r.shapes, r.faces_out, false) << " in " << secs << " s";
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
            f["error"] = {{"code", to_string(r.error->code)},
                          {"message", r.error->message},
                          {"location", location_json(r.error->where)},
                          {"text", r.error->to_string()}};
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

}  // namespace

int run_jobs(const JobOptions& o) {
    auto expanded = expand_inputs(o.inputs);
    if (!expanded) {
        std::cerr << "meshpost: " << expanded.error().to_string() << "\n";
        return kExitInput;
    }
    std::vector<std::string> all = std::move(expanded).value();
    if (all.empty()) {
        std::cerr << "meshpost: error: no input files\n";
        return kExitUsage;
    }
    std::vector<std::string> inputs;
    for (std::size_t i = 0; i < all.size(); ++i)
        if (i % o.shard_count == o.shard_index) inputs.push_back(all[i]);

    const bool batch = !o.out_dir.empty();
    if (!batch && inputs.size() != 1 && o.shard_count == 1) {
        std::cerr << "meshpost: error: " << inputs.size()
                  << " inputs need --out-dir DIR (with -o there must be exactly one input)\n";
        return kExitUsage;
    }
    if (!batch && o.output.empty()) {
        std::cerr << "meshpost: error: no output: give -o FILE (or - for standard output) or "
                     "--out-dir DIR\n";
        return kExitUsage;
    }
    std::vector<std::string> outputs;
    if (batch) {
        std::error_code ec;
        fs::create_directories(o.out_dir, ec);
        if (ec) {
            std::cerr << "meshpost: " << o.out_dir
                      << ": error[IO]: cannot create the output directory: " << ec.message()
                      << "\n";
            return kExitOutput;
        }
        std::map<std::string, int> seen;
        for (const std::string& in : inputs) {
            if (in == "-") {
                std::cerr << "meshpost: error: standard input cannot be used with --out-dir\n";
                return kExitUsage;
            }
            Format f = parse_format(o.to.empty() ? o.format : o.to);
            if (f == Format::Auto) f = format_from_extension(in);
            if (f == Format::Auto) f = Format::Glb;
            std::string stem = fs::path(in).filename().string();
            for (const char* ext : {".gz", ".wrz", ".x3dz", ".x3dvz"}) {
                if (stem.size() > std::strlen(ext) && stem.ends_with(ext)) {
                    stem.resize(stem.size() - std::strlen(ext));
                    break;
                }
            }
            stem = fs::path(stem).stem().string();
            std::string name = stem + "." + extension_for(f);
            if (int& n = seen[name]; n++ > 0)
                name = stem + "-" + std::to_string(n) + "." + extension_for(f);
            outputs.push_back((fs::path(o.out_dir) / name).string());
        }
    } else {
        outputs.assign(inputs.size(), o.output);
    }

    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const unsigned jobs = o.jobs == 0 ? cores : o.jobs;
    const unsigned file_threads = static_cast<unsigned>(std::min<std::size_t>(jobs, inputs.size()));
    const unsigned shape_threads = inputs.size() == 1 ? jobs : 1;
    std::vector<FileResult> results(inputs.size());
    {
        const bool per_level = inputs.size() == 1;
        Progress progress(per_level ? 0 : inputs.size(), ::isatty(2) && o.verbosity >= 0,
                          per_level ? "levels" : "files");
        auto run_one = [&](std::size_t i) {
            FileResult r;
            try {
                r = process(o, inputs[i], outputs[i], shape_threads,
                            per_level ? &progress : nullptr);
            } catch (const std::bad_alloc&) {
                r = FileResult{};
                r.error = make_error(ErrorCode::LimitExceeded, "out of memory",
                                     SourceLocation{inputs[i]});
                r.exit_code = kExitLimit;
            } catch (const std::exception& e) {
                r = FileResult{};
                r.error = make_error(ErrorCode::Internal, e.what(), SourceLocation{inputs[i]});
                r.exit_code = kExitInternal;
            }
            r.input = inputs[i];
            r.output = outputs[i];
            return r;
        };
        if (file_threads <= 1) {
            if (!per_level) progress.start();
            for (std::size_t i = 0; i < inputs.size(); ++i) {
                results[i] = run_one(i);
                if (!per_level) progress.tick();
            }
        } else {
            // Worker processes, not threads: see core/worker_processes.h.
            std::vector<detail::TaskOutcome> outcomes = detail::run_in_worker_processes(
                inputs.size(), file_threads,
                [&](std::size_t i) { return encode_result(run_one(i)); },
                [&](std::size_t done) { progress.set_done(done); });
            for (std::size_t i = 0; i < inputs.size(); ++i) {
                FileResult& r = results[i];
                if (outcomes[i].done && decode_result(outcomes[i].bytes, r)) continue;
                r = FileResult{};
                r.input = inputs[i];
                r.output = outputs[i];
                r.error = make_error(ErrorCode::Internal,
                                     outcomes[i].done ? "malformed result from its worker process"
                                                      : outcomes[i].failure,
                                     SourceLocation{inputs[i]});
                r.exit_code = kExitInternal;
            }
        }
    }

    int code = kExitOk;
    for (const FileResult& r : results) {
        if (r.ok && !r.stdout_bytes.empty()) {
            std::fwrite(r.stdout_bytes.data(), 1, r.stdout_bytes.size(), stdout);
            if (std::fflush(stdout) != 0) {
                std::cerr << "meshpost: -: error[IO]: cannot write standard output\n";
                code = kExitOutput;
            }
        }
        if (o.verbosity >= 1 || !r.ok) {
            for (const Diagnostic& d : r.diagnostics) std::cerr << d.to_string() << "\n";
        } else {
            std::size_t repairs = 0;
            for (const Diagnostic& d : r.diagnostics) {
                repairs += d.kind == Diagnostic::Kind::Repair;
                if (d.kind == Diagnostic::Kind::Loss) std::cerr << d.to_string() << "\n";
            }
            if (repairs && o.verbosity >= 0)
                std::cerr << r.input << ": " << repairs << " repair" << (repairs == 1 ? "" : "s")
                          << " (see -v or --report)\n";
        }
        if (!r.ok) {
            std::cerr << "meshpost: " << r.error->to_string() << "\n";
            if (code == kExitOk || r.exit_code < code) code = r.exit_code;
            continue;
        }
        if (o.verbosity >= 0) std::cerr << summary_line(r) << "\n";
        if (o.stats || o.verbosity >= 1) {
            print_restore_stats(r.restore, std::cerr);
            print_stats_table(r, std::cerr);
        }
    }
    if (!o.report.empty()) {
        const std::string text = report_json(o, results).dump(2) + "\n";
        const std::vector<std::uint8_t> bytes(text.begin(), text.end());
        const detail::PendingFile f{o.report, bytes};
        auto st = detail::write_files_atomically(std::span<const detail::PendingFile>(&f, 1));
        if (!st) {
            std::cerr << "meshpost: " << st.error().to_string() << "\n";
            if (code == kExitOk) code = kExitOutput;
        }
    }
    return code;
}

int run_info(const std::string& input, const ReadOptions& read, bool as_json, double threshold) {
    Result<Decoded> d = [&]() -> Result<Decoded> { return read_scene(fs::path(input), read); }();
    if (!d) {
        std::cerr << "meshpost: " << d.error().to_string() << "\n";
        return exit_code_for(d.error(), false);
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
    std::cout << input << ": " << d->scene.source_format << ", " << d->scene.shapes.size()
              << " shapes, " << d->scene.nodes.size() << " nodes, " << d->scene.materials.size()
              << " materials, " << d->scene.textures.size() << " textures\n";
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
                      << "; histogram over [-1,1]: " << sj["flatness"]["histogram"].dump() << "\n";
        }
    }
    for (const auto& dg : j["diagnostics"]) std::cout << dg.get<std::string>() << "\n";
    return kExitOk;
}

}  // namespace meshpost::cli
