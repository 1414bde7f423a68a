// SPDX-License-Identifier: Apache-2.0
// A progress line on stderr (only when it is a terminal and the work lasts over a
// second): files in batch mode; for a single file its phases: reading, each
// refinement level, writing ("encoding" until the bytes flow, then the bytes written so far);
// cleared at the end. Its thread starts with start(), or with the first count or the write phase,
// so that it is not running while the file is decoded (decoders fork, see io/decode_guard.h); the
// read phase is printed at once, from the calling thread, for inputs large enough to take a while.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace meshpost::cli {

class Progress {
public:
    /// `unit` is "levels" (one file: its phases) or "files" (a batch); the line goes
    /// to `out` (stderr; tests give a file).
    Progress(std::size_t total, bool enabled, const char* unit, std::FILE* out = stderr);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;
    void start();
    void tick() { ++done_; }
    void set_done(std::size_t n);
    void add_total(std::size_t n);
    /// Shows `label` instead of the count ("" goes back to the count). "reading
    /// ..." is printed at once when `bytes` is large; other phases start the thread.
    /// "writing ..." shows the bytes this process has written since (Linux's
    /// /proc/self/io), so that a long write is seen to advance; until the first
    /// kEncodingBelow bytes it shows "encoding (Ns)", since most writers encode the
    /// whole file in memory before they write it.
    void phase(const std::string& label, std::uint64_t bytes);

    /// The bytes written in this "writing ..." phase when the caller counts them
    /// itself (standard output); otherwise /proc/self/io is read.
    void wrote(std::uint64_t bytes) {
        counted_ = bytes;
        counting_ = true;
    }

    /// Bytes this process has written so far (write(2) calls), if the system says.
    static std::optional<std::uint64_t> bytes_written();

    /// Fewer bytes than this written in the write phase: still encoding.
    static constexpr std::uint64_t kEncodingBelow = 4096;

private:
    void loop();
    void print(const std::string& text);
    std::atomic<std::size_t> total_;
    bool enabled_;
    const char* unit_;
    std::FILE* out_;
    std::optional<std::uint64_t> written_at_phase_;
    std::uint64_t printed_ = 0, printed_at_phase_ = 0;  ///< bytes of this line printed
    std::chrono::steady_clock::time_point phase_start_;
    std::atomic<std::size_t> done_{0};
    std::atomic<std::uint64_t> counted_{0};
    std::atomic<bool> counting_{false};
    bool stop_ = false, shown_ = false, running_ = false;
    std::mutex m_;
    std::condition_variable cv_;
    std::thread thread_;
    std::string label_;
};

}  // namespace meshpost::cli
