// SPDX-License-Identifier: Apache-2.0
#include "cli/inputs.h"

#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "meshpost/io.h"

namespace fs = std::filesystem;

namespace meshpost::cli {

Result<Decoded> read_input(const std::string& input, const ReadOptions& options,
                           std::uint64_t* bytes) {
    if (input != "-") {
        if (bytes != nullptr) {
            std::error_code ec;
            const auto size = fs::file_size(input, ec);
            *bytes = ec ? 0 : size;
        }
        return read_scene(fs::path(input), options);
    }
    if (::isatty(0))
        return make_error(ErrorCode::Usage,
                          "standard input is a terminal, and meshpost reads a mesh file from it: "
                          "pipe or redirect one (cat mesh.drc | meshpost info -, or "
                          "meshpost info - < mesh.drc), or name the file",
                          SourceLocation{"stdin"});
    struct stat st {};
    if (bytes == nullptr || (::fstat(0, &st) == 0 && S_ISREG(st.st_mode))) {
        if (bytes != nullptr) {
            const off_t at = ::lseek(0, 0, SEEK_CUR);
            *bytes = static_cast<std::uint64_t>(st.st_size - (at > 0 ? at : 0));
        }
        return read_scene(fs::path("-"), options);
    }
    // A pipe: the bytes go through a socket pair that counts them, so the reader
    // still streams (VRML/X3D classic shape by shape). A socket, so that a reader that
    // stops early gives the pump EPIPE (MSG_NOSIGNAL), not SIGPIPE.
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, sv) != 0) {
        *bytes = 0;
        return read_scene(fs::path("-"), options);
    }
    std::atomic<std::uint64_t> counted{0};
    std::thread pump([&counted, out = sv[1]] {
        char buf[1 << 16];
        for (;;) {
            const ssize_t n = ::read(0, buf, sizeof buf);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) break;
            counted += static_cast<std::uint64_t>(n);
            for (ssize_t off = 0; off < n;) {
                const ssize_t w =
                    ::send(out, buf + off, static_cast<std::size_t>(n - off), MSG_NOSIGNAL);
                if (w < 0 && errno == EINTR) continue;
                if (w <= 0) {
                    ::close(out);
                    return;
                }
                off += w;
            }
        }
        ::close(out);
    });
    Result<Decoded> decoded = read_scene_fd(sv[0], "-", options);
    ::shutdown(sv[0], SHUT_RDWR);  // a pump still writing stops (the reader is done)
    pump.join();
    ::close(sv[0]);
    *bytes = counted;
    return decoded;
}

Result<std::vector<InputFile>> expand_inputs(const std::vector<std::string>& args,
                                             const std::string& skip_dir,
                                             std::vector<std::string>* notes) {
    std::vector<InputFile> out;
    auto file = [&](const std::string& a) {
        out.push_back({a, a == "-" ? a : fs::path(a).filename().string(), {}});
    };
    for (const std::string& a : args) {
        if (a == "-") {
            file(a);
        } else if (a.size() > 1 && a[0] == '@') {
            std::ifstream in(a.substr(1));
            if (!in)
                return make_error(ErrorCode::Io, "cannot read the list file",
                                  SourceLocation{a.substr(1)});
            std::string line;
            for (std::size_t number = 1; std::getline(in, line); ++number) {
                while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
                    line.pop_back();
                if (line.empty() || line[0] == '#') continue;
                file(line);
                out.back().listed_at = a.substr(1) + ":" + std::to_string(number);
            }
        } else if (fs::is_directory(a)) {
            std::vector<InputFile> found;
            std::error_code ec;
            for (auto it = fs::recursive_directory_iterator(a, ec);
                 !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
                std::error_code same;
                if (!skip_dir.empty() && it->is_directory() &&
                    fs::equivalent(it->path(), skip_dir, same) && !same) {
                    // A second run into the same --out-dir would refine its outputs.
                    it.disable_recursion_pending();
                    if (notes)
                        notes->push_back(it->path().string() + " is not read: it is the --out-dir");
                    continue;
                }
                if (it->is_regular_file() &&
                    format_from_extension(it->path().string()) != Format::Auto)
                    found.push_back(
                        {it->path().string(), it->path().lexically_relative(a).string(), {}});
            }
            std::sort(found.begin(), found.end(),
                      [](const InputFile& x, const InputFile& y) { return x.path < y.path; });
            out.insert(out.end(), found.begin(), found.end());
        } else {
            file(a);
        }
    }
    return out;
}

std::vector<InputFile> shard(const std::vector<InputFile>& all, unsigned index, unsigned count) {
    std::vector<InputFile> inputs;
    for (std::size_t i = index; i < all.size(); i += count) inputs.push_back(all[i]);
    return inputs;
}

namespace {

std::optional<unsigned> number(const char* s) {
    if (!s || !*s) return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const unsigned long v = std::strtoul(s, &end, 10);
    if (*end != '\0' || errno != 0 || v > 0xffffffffu || s[0] == '-') return std::nullopt;
    return static_cast<unsigned>(v);
}

}  // namespace

Result<ShardSpec> shard_from_environment(std::optional<unsigned> count,
                                         const std::function<const char*(const char*)>& getenv) {
    auto bad = [](const std::string& var, const char* value) {
        return make_error(ErrorCode::Usage, "--shard auto: " + var + "='" +
                                                std::string(value ? value : "") +
                                                "' is not a non-negative integer");
    };
    ShardSpec s;
    std::string source;
    if (const char* id = getenv("SLURM_ARRAY_TASK_ID")) {
        const auto i = number(id);
        if (!i) return bad("SLURM_ARRAY_TASK_ID", id);
        // --array=MIN-MAX:STEP runs the IDs MIN, MIN+STEP, ..., COUNT of them.
        unsigned min = 0, step = 1;
        if (const char* m = getenv("SLURM_ARRAY_TASK_MIN")) {
            const auto v = number(m);
            if (!v) return bad("SLURM_ARRAY_TASK_MIN", m);
            if (*v > *i)
                return make_error(ErrorCode::Usage,
                                  "--shard auto: SLURM_ARRAY_TASK_ID=" + std::string(id) +
                                      " is below SLURM_ARRAY_TASK_MIN=" + std::string(m));
            min = *v;
        }
        if (const char* st = getenv("SLURM_ARRAY_TASK_STEP")) {
            const auto v = number(st);
            if (!v) return bad("SLURM_ARRAY_TASK_STEP", st);
            if (*v == 0)
                return make_error(ErrorCode::Usage,
                                  "--shard auto: SLURM_ARRAY_TASK_STEP=0 (a job array's step "
                                  "is at least 1)");
            step = *v;
        }
        if ((*i - min) % step != 0)
            return make_error(ErrorCode::Usage,
                              "--shard auto: SLURM_ARRAY_TASK_ID=" + std::string(id) +
                                  " is not SLURM_ARRAY_TASK_MIN=" + std::to_string(min) +
                                  " plus a multiple of SLURM_ARRAY_TASK_STEP=" +
                                  std::to_string(step) + "; give --shard I/N");
        s.index = (*i - min) / step;
        const char* n = getenv("SLURM_ARRAY_TASK_COUNT");
        const auto c = number(n);
        if (n && (!c || *c == 0)) return bad("SLURM_ARRAY_TASK_COUNT", n);
        if (!count && !c) return bad("SLURM_ARRAY_TASK_COUNT", n);
        if (count && c && *count != *c)
            // A count other than the array's: some files no task takes, or taken twice.
            return make_error(ErrorCode::Usage,
                              "--shard auto/" + std::to_string(*count) +
                                  ": the job array has SLURM_ARRAY_TASK_COUNT=" +
                                  std::to_string(*c) + " tasks, not " + std::to_string(*count) +
                                  " (with N other than the task count some files are never "
                                  "processed); give --shard auto, or auto/" +
                                  std::to_string(*c));
        s.count = count ? *count : *c;
        if (const char* mx = getenv("SLURM_ARRAY_TASK_MAX"); mx && c) {
            // MIN-MAX:STEP with COUNT tasks; a list (--array=1,3,7) is not evenly spaced.
            const auto v = number(mx);
            if (!v || *v < min) return bad("SLURM_ARRAY_TASK_MAX", mx);
            if ((*v - min) / step + 1 != *c)
                return make_error(ErrorCode::Usage,
                                  "--shard auto: the job array's IDs are not evenly spaced (MIN=" +
                                      std::to_string(min) + ", MAX=" + std::to_string(*v) +
                                      ", STEP=" + std::to_string(step) +
                                      " but COUNT=" + std::to_string(*c) +
                                      "); give --array=A-B[:S], or --shard I/N");
        }
        source = "SLURM_ARRAY_TASK_ID";
    } else {
        const char* var = nullptr;
        for (const char* v : {"JOB_COMPLETION_INDEX", "AWS_BATCH_JOB_ARRAY_INDEX"})
            if (getenv(v)) {
                var = v;
                break;
            }
        if (!var)
            return make_error(ErrorCode::Usage,
                              "--shard auto: no job-array index in the environment "
                              "(SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX, "
                              "AWS_BATCH_JOB_ARRAY_INDEX); give --shard I/N");
        const auto i = number(getenv(var));
        if (!i) return bad(var, getenv(var));
        if (!count)
            return make_error(ErrorCode::Usage, std::string("--shard auto: ") + var +
                                                    " gives the index only; give the count "
                                                    "as --shard auto/N");
        s.index = *i;
        s.count = *count;
        source = var;
    }
    if (s.index >= s.count)
        return make_error(ErrorCode::Usage, "--shard auto: index " + std::to_string(s.index) +
                                                " (from " + source + ") is not below the count " +
                                                std::to_string(s.count));
    return s;
}

}  // namespace meshpost::cli
