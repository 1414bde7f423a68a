// SPDX-License-Identifier: Apache-2.0
// Batch runs: the output names, files in worker processes (and the wire format
// their results come back in), then the summaries and the report.
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <span>
#include <thread>
#include <type_traits>

#include "cli/cli.h"
#include "cli/formats.h"
#include "cli/inputs.h"
#include "cli/job.h"
#include "cli/pipeline.h"
#include "cli/progress.h"
#include "cli/read_files.h"
#include "cli/report.h"
#include "core/atomic_file.h"
#include "core/wire.h"
#include "core/worker_processes.h"

namespace fs = std::filesystem;

namespace meshpost::cli {
namespace {

// A FileResult as bytes, for the trip back from a batch worker process.
std::vector<std::uint8_t> encode_result(const FileResult& r) {
    detail::ByteWriter w;
    w.str(r.input);
    w.str(r.output);
    w.u8(r.ok ? 1 : 0);
    w.u32(static_cast<std::uint32_t>(r.exit_code));
    w.u8(r.error ? 1 : 0);
    if (r.error) detail::write_error(w, *r.error);
    w.u8(r.strict_refusal ? 1 : 0);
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
    std::uint8_t strict_refusal = 0;
    if (!rd.u8(strict_refusal)) return false;
    r.strict_refusal = strict_refusal != 0;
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

volatile std::sig_atomic_t g_interrupted = 0;

// The signal that stopped the batch (SIGINT or SIGTERM), 0 while none did.
// 1 while files are processed in this process (-j 1), whose file in progress
// cannot be cut short: the first signal says so, a second one stops at once.
volatile std::sig_atomic_t g_finishing_in_process = 0;

extern "C" void on_interrupt(int sig) {
    if (g_interrupted != 0) {
        // A second signal: stop now, as without a batch (outputs are unnamed
        // temporary files until finished, so nothing partial is left).
        std::signal(sig, SIG_DFL);
        std::raise(sig);
        return;
    }
    g_interrupted = sig;
    if (g_finishing_in_process) {
        static const char kMessage[] =
            "\nmeshpost: stopping after the file in progress (send the signal again, e.g. "
            "Ctrl-C, to stop at once, without the report)\n";
        [[maybe_unused]] const auto n = ::write(2, kMessage, sizeof kMessage - 1);
    }
}

// While a batch runs, SIGINT and SIGTERM stop it between files instead of killing
// the process: the files that finished are summarised and reported, exit 130.
class InterruptGuard {
public:
    explicit InterruptGuard(bool enabled) : enabled_(enabled) {
        g_interrupted = 0;
        if (!enabled_) return;
        struct sigaction sa {};
        sa.sa_handler = on_interrupt;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGINT, &sa, &old_int_);
        sigaction(SIGTERM, &sa, &old_term_);
    }
    ~InterruptGuard() {
        if (!enabled_) return;
        sigaction(SIGINT, &old_int_, nullptr);
        sigaction(SIGTERM, &old_term_, nullptr);
    }
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;

private:
    bool enabled_;
    struct sigaction old_int_ {
    }, old_term_{};
};

bool same_file(const std::string& a, const std::string& b) {
    std::error_code ec;
    return fs::exists(b, ec) && fs::equivalent(a, b, ec) && !ec;
}

// Batch outputs: each input's path below its directory argument (or its file
// name), with the output format's extension, under --out-dir. Two inputs that
// would write the same file (cube.drc, cube.obj) keep their extension in the name
// (cube.drc.glb, cube.obj.glb); any clash left is an error.
Result<std::vector<std::string>> batch_outputs(const JobOptions& o,
                                               const std::vector<InputFile>& inputs) {
    std::vector<std::string> names, full;
    const std::string& to = o.to.empty() ? o.format : o.to;
    for (const InputFile& in : inputs) {
        if (in.path == "-")
            return make_error(ErrorCode::Usage, "standard input cannot be used with --out-dir");
        Format f = parse_format(to);
        if (f == Format::Auto) f = format_from_extension(in.path);
        if (f == Format::Auto) f = Format::Glb;
        const std::string ext = extension_for(to, f);
        const fs::path rel(in.relative);
        const std::string file = rel.filename().string();
        std::string stem = file;
        bool stripped = false;
        for (const char* gz : {".wrz", ".x3dz", ".x3dvz"}) {
            if (stem.size() > std::strlen(gz) && stem.ends_with(gz)) {
                stem.resize(stem.size() - std::strlen(gz));
                stripped = true;
                break;
            }
        }
        if (!stripped) {
            if (stem.size() > 3 && stem.ends_with(".gz")) stem.resize(stem.size() - 3);
            stem = fs::path(stem).stem().string();
        }
        names.push_back((rel.parent_path() / (stem + "." + ext)).string());
        full.push_back((rel.parent_path() / (file + "." + ext)).string());
    }
    std::map<std::string, int> count;
    for (const std::string& n : names) ++count[n];
    std::map<std::string, std::size_t> taken;
    std::vector<std::string> out;
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        const std::string& name = count[names[i]] > 1 ? full[i] : names[i];
        if (const auto [it, fresh] = taken.emplace(name, i); !fresh)
            return make_error(ErrorCode::Usage, inputs[it->second].path + " and " + inputs[i].path +
                                                    " would both write " +
                                                    (fs::path(o.out_dir) / name).string() +
                                                    "; run them into different --out-dir");
        out.push_back((fs::path(o.out_dir) / name).string());
    }
    return out;
}

// Why a run found no input files: the directories and @lists that gave none.
std::string no_input_files_why(const std::vector<std::string>& args) {
    std::vector<std::string> dirs, lists;
    for (const std::string& a : args) {
        std::error_code ec;
        if (a.size() > 1 && a[0] == '@')
            lists.push_back(a.substr(1));
        else if (fs::is_directory(a, ec))
            dirs.push_back(a);
    }
    auto join = [](const std::vector<std::string>& v) {
        std::string out;
        for (std::size_t i = 0; i < v.size(); ++i)
            out += (i == 0 ? "" : i + 1 == v.size() ? " and " : ", ") + v[i];
        return out;
    };
    std::string why;
    if (!dirs.empty())
        why = ": the director" + std::string(dirs.size() == 1 ? "y " : "ies ") + join(dirs) +
              (dirs.size() == 1 ? " has" : " have") +
              " no file with a mesh extension in it or below it (known: " + known_format_list() +
              ")";
    if (!lists.empty())
        why += (why.empty() ? ": " : "; ") + std::string("the list file") +
               (lists.size() == 1 ? " " : "s ") + join(lists) + " name" +
               (lists.size() == 1 ? "s" : "") + " no file";
    return why;
}

// The single output's checks, before anything is read.
std::optional<std::string> check_single_output(const JobOptions& o) {
    if (o.output == "-") {
        if (o.format.empty()) return "-o - needs --format (one of " + known_format_list() + ")";
        // Binary bytes would garble a terminal (as gzip refuses to write them there).
        const Format f = parse_format(o.format);
        if (::isatty(1) && (is_gzip_name(o.format) || f == Format::Glb || f == Format::Drc ||
                            f == Format::Ply || f == Format::Stl))
            return "standard output is a terminal, and " + o.format +
                   " is binary: redirect it (> file, | command) or give -o FILE";
        return std::nullopt;
    }
    std::error_code ec;
    if (fs::is_directory(o.output, ec))
        return o.output + " is a directory: give a file name, or --out-dir " + o.output;
    if (!o.output.empty() && o.output.back() == '/')
        return o.output + " ends in '/': give a file name, or --out-dir " + o.output;
    if (o.format.empty() && format_from_extension(o.output) == Format::Auto)
        return o.output +
               ": cannot tell the output format from the extension (known: " + known_format_list() +
               ", each optionally .gz), or give --format";
    return std::nullopt;
}

// A warning about an option ("--qp has no effect on ply output") is the same for
// every file of a batch that it is about: said once per run (`said`), without a
// file name (the review's batch repeated it once per file).
bool option_warning(const Diagnostic& d) {
    return d.kind == Diagnostic::Kind::Warning && d.message.starts_with("--") &&
           (d.message.find(" has no effect on ") != std::string::npos ||
            d.message.find(" have no effect on ") != std::string::npos);
}

void print_diagnostic(const Diagnostic& d, std::set<std::string>* said) {
    if (said && option_warning(d)) {
        if (said->insert(d.message).second) std::cerr << "meshpost: warning: " << d.message << "\n";
        return;
    }
    std::cerr << d.to_string() << "\n";
}

void print_diagnostics(const JobOptions& o, const FileResult& r, std::set<std::string>* said) {
    if (o.verbosity >= 1 || !r.ok) {
        for (const Diagnostic& d : r.diagnostics) print_diagnostic(d, said);
        return;
    }
    std::size_t repairs = 0;
    for (const Diagnostic& d : r.diagnostics) {
        repairs += d.kind == Diagnostic::Kind::Repair;
        if (d.kind == Diagnostic::Kind::Loss || d.kind == Diagnostic::Kind::Warning)
            print_diagnostic(d, said);
    }
    if (repairs && o.verbosity >= 0)
        std::cerr << r.input << ": " << repairs << " repair" << (repairs == 1 ? "" : "s")
                  << " (see -v or --report)\n";
}

}  // namespace

/// Writes `bytes` to standard output in 1 MiB pieces, telling `progress` (if any)
/// how far it has got; false when a write fails.
bool write_stdout(const std::vector<std::uint8_t>& bytes, Progress* progress) {
    constexpr std::size_t kPiece = std::size_t(1) << 20;
    if (progress) progress->wrote(0);
    for (std::size_t at = 0; at < bytes.size(); at += kPiece) {
        const std::size_t n = std::min(kPiece, bytes.size() - at);
        if (std::fwrite(bytes.data() + at, 1, n, stdout) != n) return false;
        if (progress) progress->wrote(at + n);
    }
    return std::fflush(stdout) == 0;
}

int run_jobs(const JobOptions& o) {
    std::vector<std::string> walk_notes;
    auto expanded = expand_inputs(o.inputs, o.out_dir, &walk_notes);
    if (!expanded) {
        std::cerr << "meshpost: " << expanded.error().to_string() << "\n";
        return kExitInput;
    }
    const std::vector<InputFile> all = std::move(expanded).value();
    if (o.verbosity >= 1 || (all.empty() && o.verbosity >= 0))
        for (const std::string& n : walk_notes) std::cerr << "meshpost: note: " << n << "\n";
    if (all.empty()) {
        std::cerr << "meshpost: error: no input files" << no_input_files_why(o.inputs) << "\n";
        return kExitUsage;
    }
    const std::vector<InputFile> inputs = shard(all, o.shard_index, o.shard_count);
    if (o.shard_count > 1 && o.out_dir.empty()) {
        std::cerr << "meshpost: error: --shard splits a batch: give --out-dir DIR (with -o "
                     "there is one output, which a shard might not write)\n";
        return kExitUsage;
    }
    if (inputs.empty()) {
        // A shard past the end of a short list: nothing to do, said so.
        if (o.verbosity >= 0)
            std::cerr << "meshpost: note: shard " << o.shard_index << "/" << o.shard_count
                      << " has no inputs (" << all.size() << " input"
                      << (all.size() == 1 ? "" : "s") << " in all)\n";
        return kExitOk;
    }

    const bool batch = !o.out_dir.empty();
    if (!batch && inputs.size() != 1) {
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
        // Named over the whole list, not the shard's part of it: the shards of one
        // batch into one --out-dir then pick the same names as one unsharded run
        // (cube.drc.glb beside cube.obj.glb even when they fall in different shards).
        auto names = batch_outputs(o, all);
        if (!names) {
            std::cerr << "meshpost: error: " << names.error().message << "\n";
            return kExitUsage;
        }
        for (std::size_t i = o.shard_index; i < names->size(); i += o.shard_count)
            outputs.push_back((*names)[i]);
        std::set<fs::path> dirs{fs::path(o.out_dir)};
        for (const std::string& out : outputs) dirs.insert(fs::path(out).parent_path());
        for (const fs::path& dir : dirs) {
            std::error_code ec;
            fs::create_directories(dir, ec);
            if (ec) {
                std::cerr << "meshpost: " << dir.string()
                          << ": error[IO]: cannot create the output directory: " << ec.message()
                          << "\n";
                return kExitOutput;
            }
        }
    } else {
        if (const auto bad = check_single_output(o)) {
            std::cerr << "meshpost: error: " << *bad << "\n";
            return kExitUsage;
        }
        outputs.assign(inputs.size(), o.output);
    }
    // Every file this run reads (the inputs, and the buffers and images of glTF
    // inputs): no output, nor a file an output writes beside it (a .gltf's .bin),
    // may replace one. The images a .gltf output writes are checked once the scene
    // is read (process), since their names come from it.
    const ReadFiles read =
        o.overwrite
            ? ReadFiles{}
            : ReadFiles::of(all, o.input_format, batch ? "an input of this batch" : "an input");
    const Format given_format = parse_format(o.format);
    auto format_of = [&](const std::string& out) {
        return given_format != Format::Auto ? given_format : format_from_extension(out);
    };
    if (!o.overwrite && !o.report.empty() && o.report != "-") {
        // The report is an output too: never over an input or a mesh output.
        if (const std::string* what = read.find(o.report)) {
            std::cerr << "meshpost: error: --report " << o.report << " is " << *what
                      << "; writing it would replace it: give another --report (or --overwrite)\n";
            return kExitUsage;
        }
        // Through symbolic links (also to files not there yet): where the bytes land.
        const fs::path report = fs::absolute(detail::followed_links(o.report)).lexically_normal();
        for (const std::string& out : outputs) {
            if (out == "-") continue;
            std::vector<std::string> written = side_files(out, format_of(out));
            written.insert(written.begin(), out);
            for (const std::string& w : written)
                if (w == o.report || same_file(w, o.report) ||
                    fs::absolute(detail::followed_links(w)).lexically_normal() == report) {
                    std::cerr << "meshpost: error: --report " << o.report << " is also "
                              << (w == out ? "a mesh output"
                                           : "a file the output " + out + " writes")
                              << "; give another --report\n";
                    return kExitUsage;
                }
        }
    }
    if (!o.overwrite) {
        const std::string another = batch ? "another --out-dir" : "another -o";
        for (const std::string& out : outputs) {
            if (out == "-") continue;
            std::string clash;
            if (const std::string* what = read.find(out))
                clash = out + " is " + *what;
            else
                clash = side_file_clash(side_files(out, format_of(out)), out, read);
            if (clash.empty()) continue;
            std::cerr << "meshpost: error: " << clash
                      << "; writing it would replace it: give --overwrite to do so, or " << another
                      << "\n";
            return kExitUsage;
        }
    }

    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const unsigned jobs = o.jobs == 0 ? cores : o.jobs;
    const unsigned file_threads = static_cast<unsigned>(std::min<std::size_t>(jobs, inputs.size()));
    const unsigned shape_threads = inputs.size() == 1 ? jobs : 1;
    std::vector<FileResult> results(inputs.size());
    std::vector<bool> finished(inputs.size(), false);
    const InterruptGuard interrupts(batch);
    bool stdout_failed = false;
    {
        const bool per_level = inputs.size() == 1;
        Progress progress(per_level ? 0 : inputs.size(), ::isatty(2) && o.verbosity >= 0,
                          per_level ? "levels" : "files");
        auto run_one = [&](std::size_t i) {
            FileResult r;
            try {
                r = process(o, inputs[i].path, outputs[i], shape_threads,
                            per_level ? &progress : nullptr, &read);
            } catch (const std::bad_alloc&) {
                r = FileResult{};
                r.error = make_error(ErrorCode::LimitExceeded, "out of memory",
                                     SourceLocation{inputs[i].path});
                r.exit_code = kExitLimit;
            } catch (const std::exception& e) {
                r = FileResult{};
                r.error = make_error(ErrorCode::Internal, e.what(), SourceLocation{inputs[i].path});
                r.exit_code = kExitInternal;
            }
            r.input = inputs[i].path;
            r.output = outputs[i];
            // A file named in an @list: its error says where (a missing file's
            // name alone does not tell which list line to fix).
            if (r.error && !inputs[i].listed_at.empty() &&
                (r.error->where.file == inputs[i].path || r.error->where.file.empty()))
                r.error->message += " (named in " + inputs[i].listed_at + ")";
            return r;
        };
        if (file_threads <= 1) {
            if (!per_level) progress.start();
            g_finishing_in_process = batch ? 1 : 0;
            for (std::size_t i = 0; i < inputs.size() && !g_interrupted; ++i) {
                results[i] = run_one(i);
                finished[i] = true;
                if (!per_level) progress.tick();
                // One file to standard output: written while its progress line,
                // still in the writing phase, counts the bytes (a slow reader of
                // the pipe is seen to advance).
                if (per_level && results[i].ok && !results[i].stdout_bytes.empty()) {
                    stdout_failed = !write_stdout(results[i].stdout_bytes, &progress);
                    results[i].stdout_bytes.clear();
                    results[i].stdout_bytes.shrink_to_fit();
                }
            }
            g_finishing_in_process = 0;
        } else {
            // Worker processes, not threads: see core/worker_processes.h.
            std::vector<detail::TaskOutcome> outcomes = detail::run_in_worker_processes(
                inputs.size(), file_threads,
                [&](std::size_t i) { return encode_result(run_one(i)); },
                [&](std::size_t done) { progress.set_done(done); }, &g_interrupted);
            for (std::size_t i = 0; i < inputs.size(); ++i) {
                FileResult& r = results[i];
                if (outcomes[i].done && decode_result(outcomes[i].bytes, r)) {
                    finished[i] = true;
                    continue;
                }
                if (g_interrupted) continue;
                finished[i] = true;
                r = FileResult{};
                r.input = inputs[i].path;
                r.output = outputs[i];
                r.error = make_error(ErrorCode::Internal,
                                     outcomes[i].done ? "malformed result from its worker process"
                                                      : outcomes[i].failure,
                                     SourceLocation{inputs[i].path});
                r.exit_code = kExitInternal;
            }
        }
    }
    const int signal_number = static_cast<int>(g_interrupted);
    const bool interrupted = signal_number != 0;
    std::vector<std::string> not_finished;
    if (interrupted) {
        // Only what finished is summarised and reported; the rest is named.
        std::vector<FileResult> done;
        for (std::size_t i = 0; i < results.size(); ++i) {
            if (finished[i])
                done.push_back(std::move(results[i]));
            else
                not_finished.push_back(inputs[i].path);
        }
        results = std::move(done);
    }

    int code = kExitOk;
    std::set<std::string> said;  // option warnings of a batch, said once
    for (const FileResult& r : results) {
        if (r.ok && !r.stdout_bytes.empty())
            stdout_failed |= !write_stdout(r.stdout_bytes, nullptr);
        if (r.ok && r.output == "-" && stdout_failed) {
            std::cerr << "meshpost: -: error[IO]: cannot write standard output\n";
            code = kExitOutput;
            stdout_failed = false;
        }
        print_diagnostics(o, r, inputs.size() > 1 ? &said : nullptr);
        if (!r.ok) {
            // A failed job always carries its error; a missing one still names the file.
            std::cerr << "meshpost: " << error_text(r) << "\n";
            if (code == kExitOk || r.exit_code < code) code = r.exit_code;
            continue;
        }
        if (o.verbosity >= 0) std::cerr << summary_line(r) << "\n";
        if (o.stats || o.verbosity >= 1) {
            print_restore_stats(r.restore, std::cerr);
            print_stats_table(r, std::cerr);
        }
    }
    if (batch && !interrupted && inputs.size() > 1 && o.verbosity >= 0) {
        // The tally a long batch's scrolled-away lines add up to.
        std::size_t failed = 0;
        for (const FileResult& r : results) failed += !r.ok;
        std::cerr << "meshpost: " << results.size() - failed << " of " << results.size()
                  << " files done";
        if (failed) std::cerr << ", " << failed << " failed";
        std::cerr << "\n";
    }
    const char* signal_name = signal_number == SIGTERM ? "SIGTERM" : "SIGINT";
    if (interrupted) {
        std::cerr << "meshpost: interrupted (" << signal_name << ") after " << results.size()
                  << " of " << inputs.size() << " files; not finished:";
        const std::size_t shown = std::min<std::size_t>(not_finished.size(), 10);
        for (std::size_t k = 0; k < shown; ++k) std::cerr << " " << not_finished[k];
        if (shown < not_finished.size())
            std::cerr << " and " << not_finished.size() - shown << " more"
                      << (o.report.empty() ? "" : " (all in the report)");
        std::cerr << "\n";
    }
    if (!o.report.empty()) {
        auto doc = report_json(o, results);
        if (interrupted) {
            doc["summary"]["interrupted"] = true;
            doc["summary"]["signal"] = signal_name;
            doc["summary"]["inputs"] = inputs.size();
            doc["summary"]["not_finished"] = not_finished;
        }
        const std::string text = doc.dump(2) + "\n";
        if (o.report == "-") {
            std::fwrite(text.data(), 1, text.size(), stdout);
            if (std::fflush(stdout) != 0 && code == kExitOk) code = kExitOutput;
        } else {
            const std::vector<std::uint8_t> bytes(text.begin(), text.end());
            const detail::PendingFile f{o.report, bytes};
            auto st = detail::write_files_atomically(std::span<const detail::PendingFile>(&f, 1));
            if (!st) {
                std::cerr << "meshpost: " << st.error().to_string() << "\n";
                if (code == kExitOk) code = kExitOutput;
            }
        }
    }
    return interrupted ? 128 + signal_number : code;
}

}  // namespace meshpost::cli
