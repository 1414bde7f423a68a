// SPDX-License-Identifier: Apache-2.0
#include "core/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

namespace meshpost::detail {
namespace {

Error io_error(const std::filesystem::path& p, const std::string& what) {
    return make_error(ErrorCode::Io, what + ": " + std::strerror(errno),
                      SourceLocation{p.string(), 0, 0, 0, false});
}

// Test hook: MESHPOST_FAIL_WRITE_AFTER=N makes a write fail after N bytes.
long long fail_after() {
    const char* v = std::getenv("MESHPOST_FAIL_WRITE_AFTER");
    return v ? std::atoll(v) : -1;
}

// Where the bytes for `target` go. `path` is the file to replace atomically: the
// target itself, or, through symbolic links, the file they name (so the link stays
// a link, as with a shell redirection). `in_place`: a FIFO or character device,
// written directly (renaming over /dev/null would replace the device).
struct Destination {
    std::filesystem::path path;
    bool in_place = false;
};

Result<Destination> destination_of(const std::filesystem::path& target, int depth = 0) {
    struct stat st {};
    if (::lstat(target.c_str(), &st) != 0) {
        if (errno == ENOENT) return Destination{target, false};  // a new file
        return io_error(target, "cannot stat");
    }
    if (S_ISREG(st.st_mode)) return Destination{target, false};
    struct stat fst {};
    if (::stat(target.c_str(), &fst) != 0) {
        // A link to nothing: the file it names is made, as `> link` would.
        if (errno != ENOENT || !S_ISLNK(st.st_mode) || depth > 40)
            return io_error(target, "cannot follow the symbolic link");
        std::error_code ec;
        const std::filesystem::path to = std::filesystem::read_symlink(target, ec);
        if (ec) return io_error(target, "cannot read the symbolic link");
        return destination_of(to.is_absolute() ? to : target.parent_path() / to, depth + 1);
    }
    if (S_ISREG(fst.st_mode)) {
        // Through the links (also /proc/self/fd/N) to the regular file they name.
        char* real = ::realpath(target.c_str(), nullptr);
        if (!real) return io_error(target, "cannot resolve the symbolic link");
        Destination d{real, false};
        std::free(real);
        return d;
    }
    if (S_ISFIFO(fst.st_mode) || S_ISCHR(fst.st_mode)) return Destination{target, true};
    const char* what = S_ISDIR(fst.st_mode)   ? "is a directory"
                       : S_ISBLK(fst.st_mode) ? "is a block device"
                                              : "is not a file (a socket?)";
    return make_error(ErrorCode::Io, std::string(what) + "; nothing was written",
                      SourceLocation{target.string(), 0, 0, 0, false});
}

// The permission bits a finished output gets: those of the file it replaces, else
// 0666 less the process's umask (read from /proc, since umask() cannot be read
// without being set).
mode_t output_mode(const std::filesystem::path& target) {
    struct stat st {};
    if (::stat(target.c_str(), &st) == 0 && S_ISREG(st.st_mode)) return st.st_mode & 07777;
    mode_t mask = 022;
    if (FILE* f = std::fopen("/proc/self/status", "r")) {
        char line[128];
        while (std::fgets(line, sizeof line, f))
            if (std::strncmp(line, "Umask:", 6) == 0) {
                mask = static_cast<mode_t>(std::strtoul(line + 6, nullptr, 8));
                break;
            }
        std::fclose(f);
    }
    return 0666 & ~mask;
}

// A FIFO or character device, opened for writing (a FIFO waits for its reader).
Result<TempFile> open_in_place(const std::filesystem::path& target) {
    TempFile t;
    t.path = target.string();
    t.in_place = true;
    t.fd = ::open(target.c_str(), O_WRONLY | O_CLOEXEC);
    if (t.fd < 0) return io_error(target, "cannot open for writing");
    return t;
}

// The bytes go to an unnamed O_TMPFILE in the target's directory, which is given
// a (hidden, temporary) name only once complete: a run killed while writing leaves
// nothing behind. Where O_TMPFILE is unsupported, a mkstemp file is used instead.
Result<TempFile> open_temp(const std::filesystem::path& target) {
    const std::filesystem::path dir =
        target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
    TempFile t;
    // "." + name + ".tmp.XXXXXX" must fit in a file name (255 bytes) too.
    std::string base = target.filename().string();
    if (base.size() > 200) base.resize(200);
    t.path = (dir / ("." + base + ".tmp.XXXXXX")).string();
    t.unnamed = true;
    t.fd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
    if (t.fd < 0) {
        if (errno == ENOENT || errno == ENOTDIR || errno == EACCES || errno == EROFS)
            return io_error(target, "cannot create a file in " + dir.string());
        t.unnamed = false;
        t.fd = mkstemp(t.path.data());
        if (t.fd < 0) return io_error(target, "cannot create a temporary file in " + dir.string());
    }
    return t;
}

void discard_temp(TempFile& t) {
    if (t.fd >= 0) ::close(t.fd);
    t.fd = -1;
    if (!t.unnamed && !t.in_place && !t.path.empty()) ::unlink(t.path.c_str());
    t.path.clear();
}

// Flushes the complete temporary and gives it its temporary name; t.fd is closed.
Status finish_temp(TempFile& t, const std::filesystem::path& target) {
    auto fail = [&](const std::string& what) {
        const Error e = io_error(target, what);
        discard_temp(t);
        return e;
    };
    if (t.in_place) {  // a device or FIFO: nothing to flush or name
        const int fd = t.fd;
        t = TempFile{};
        if (::close(fd) != 0) return io_error(target, "close failed");
        return Ok{};
    }
    if (::fchmod(t.fd, output_mode(target)) != 0 || ::fsync(t.fd) != 0) return fail("cannot flush");
    if (t.unnamed) {
        // Name the finished file: a fresh temporary name, then rename over the target.
        const std::string proc = "/proc/self/fd/" + std::to_string(t.fd);
        for (int attempt = 0;; ++attempt) {
            std::string name = t.path;
            static constexpr char kChars[] = "abcdefghijklmnopqrstuvwxyz0123456789";
            unsigned long long seed = (static_cast<unsigned long long>(::getpid()) << 20) ^
                                      reinterpret_cast<std::uintptr_t>(&name) ^
                                      (attempt * 7919ull) ^
                                      static_cast<unsigned long long>(::time(nullptr));
            for (std::size_t i = name.size() - 6; i < name.size(); ++i) {
                seed = seed * 6364136223846793005ull + 1442695040888963407ull;
                name[i] = kChars[(seed >> 33) % 36];
            }
            if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, name.c_str(), AT_SYMLINK_FOLLOW) == 0) {
                t.path = name;
                t.unnamed = false;
                break;
            }
            if (errno != EEXIST || attempt > 100) return fail("cannot name the temporary file");
        }
    }
    const int fd = t.fd;
    t.fd = -1;
    if (::close(fd) != 0) {
        const Error e = io_error(target, "close failed");
        discard_temp(t);
        return e;
    }
    return Ok{};
}

// Writes f's bytes to t (a temporary, or the device itself) and finishes it.
Status write_all(TempFile& t, const PendingFile& f) {
    auto fail = [&](const std::string& what) {
        const Error e = io_error(f.target, what);
        discard_temp(t);
        return e;
    };
    std::size_t done = 0;
    const long long limit = fail_after();
    while (done < f.bytes.size()) {
        std::size_t chunk = std::min<std::size_t>(f.bytes.size() - done, 1 << 20);
        if (limit >= 0 && done + chunk > static_cast<std::size_t>(limit)) {
            if (done >= static_cast<std::size_t>(limit)) {
                errno = EIO;
                return fail("write failed (MESHPOST_FAIL_WRITE_AFTER)");
            }
            chunk = static_cast<std::size_t>(limit) - done;
        }
        const ssize_t n = ::write(t.fd, f.bytes.data() + done, chunk);
        if (n < 0) {
            if (errno == EINTR) continue;
            return fail("write failed");
        }
        done += static_cast<std::size_t>(n);
    }
    return finish_temp(t, f.target);
}

void fsync_dir(const std::filesystem::path& target) {
    const std::filesystem::path dir =
        target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
}

}  // namespace

std::filesystem::path followed_links(const std::filesystem::path& target) {
    auto d = destination_of(target);
    return d && !d->in_place ? d->path : target;
}

Status write_files_atomically(std::span<const PendingFile> files) {
    // Every regular file's temporary first; devices are written only once all of
    // those are complete, in order with the renames.
    std::vector<Destination> dest;
    for (const PendingFile& f : files) {
        MESHPOST_ASSIGN_OR_RETURN(Destination d, destination_of(f.target));
        dest.push_back(std::move(d));
    }
    std::vector<TempFile> temps(files.size());
    auto drop_temps = [&](std::size_t from) {
        for (std::size_t j = from; j < temps.size(); ++j)
            if (!temps[j].in_place && !temps[j].path.empty()) ::unlink(temps[j].path.c_str());
    };
    for (std::size_t i = 0; i < files.size(); ++i) {
        if (dest[i].in_place) continue;
        auto t = open_temp(dest[i].path);
        if (!t) {
            drop_temps(0);
            return std::move(t).error();
        }
        if (Status st = write_all(*t, files[i]); !st) {
            drop_temps(0);
            return st;
        }
        temps[i] = std::move(t).value();
    }
    const std::filesystem::path* renamed = nullptr;
    for (std::size_t i = 0; i < files.size(); ++i) {
        if (dest[i].in_place) {
            auto t = open_in_place(dest[i].path);
            if (!t) {
                drop_temps(i + 1);
                return std::move(t).error();
            }
            if (Status st = write_all(*t, files[i]); !st) {
                drop_temps(i + 1);
                return st;
            }
            continue;
        }
        if (::rename(temps[i].path.c_str(), dest[i].path.c_str()) != 0) {
            const Error e = io_error(files[i].target, "cannot rename the temporary file");
            drop_temps(i);
            return e;
        }
        renamed = &dest[i].path;
    }
    if (renamed) fsync_dir(*renamed);
    return Ok{};
}

Result<AtomicOutput> AtomicOutput::open(const std::filesystem::path& target) {
    MESHPOST_ASSIGN_OR_RETURN(const Destination d, destination_of(target));
    AtomicOutput out;
    out.target_ = d.path;
    if (d.in_place) {
        MESHPOST_ASSIGN_OR_RETURN(out.temp_, open_in_place(d.path));
    } else {
        MESHPOST_ASSIGN_OR_RETURN(out.temp_, open_temp(d.path));
    }
    return out;
}

AtomicOutput::AtomicOutput(AtomicOutput&& o) noexcept
    : target_(std::move(o.target_)), temp_(std::move(o.temp_)) {
    o.temp_ = TempFile{};
}

AtomicOutput::~AtomicOutput() { discard_temp(temp_); }

Status AtomicOutput::commit() {
    const bool in_place = temp_.in_place;
    MESHPOST_TRY(finish_temp(temp_, target_));
    if (in_place) return Ok{};
    if (::rename(temp_.path.c_str(), target_.c_str()) != 0) {
        const Error e = io_error(target_, "cannot rename the temporary file");
        discard_temp(temp_);
        return e;
    }
    temp_ = TempFile{};
    fsync_dir(target_);
    return Ok{};
}

Result<InputFile> open_input_file(const std::filesystem::path& path, std::uint64_t max_bytes) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return io_error(path, "cannot open");
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const Error e = io_error(path, "cannot stat");
        ::close(fd);
        return e;
    }
    if (S_ISDIR(st.st_mode)) {
        ::close(fd);
        return make_error(ErrorCode::Io, "is a directory", SourceLocation{path.string()});
    }
    if (S_ISREG(st.st_mode) && static_cast<std::uint64_t>(st.st_size) > max_bytes) {
        ::close(fd);
        return make_error(ErrorCode::LimitExceeded,
                          "input is " + std::to_string(st.st_size) + " bytes, over the limit of " +
                              std::to_string(max_bytes) + " (raise it with --max-input-bytes)",
                          SourceLocation{path.string()});
    }
    return InputFile{fd, S_ISREG(st.st_mode), static_cast<std::uint64_t>(st.st_size)};
}

Result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& path,
                                            std::uint64_t max_bytes) {
    MESHPOST_ASSIGN_OR_RETURN(const InputFile in, open_input_file(path, max_bytes));
    const int fd = in.fd;
    std::vector<std::uint8_t> data;
    if (in.regular) data.reserve(static_cast<std::size_t>(in.size));
    std::uint8_t buf[1 << 16];
    for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR) continue;
            const Error e = io_error(path, "read failed");
            ::close(fd);
            return e;
        }
        if (n == 0) break;
        if (data.size() + static_cast<std::size_t>(n) > max_bytes) {
            ::close(fd);
            return make_error(ErrorCode::LimitExceeded,
                              "input is over the limit of " + std::to_string(max_bytes) +
                                  " bytes (raise it with --max-input-bytes)",
                              SourceLocation{path.string()});
        }
        data.insert(data.end(), buf, buf + n);
    }
    ::close(fd);
    return data;
}

}  // namespace meshpost::detail
