// SPDX-License-Identifier: Apache-2.0
// A progress line on stderr (only when it is a terminal and the work lasts over a
// second): files in batch mode; for a single file its phases: reading, each
// refinement level, writing. Its thread starts with start(), or with the first
// count or the write phase, so that it is not running while the file is decoded
// (decoders fork, see io/decode_guard.h); the read phase is printed at once, from
// the calling thread, for inputs large enough to take a while.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

namespace meshpost::cli {

class Progress {
public:
    Progress(std::size_t total, bool enabled, const char* unit);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;
    void start();
    void tick() { ++done_; }
    void set_done(std::size_t n);
    void add_total(std::size_t n);
    /// Shows `label` instead of the count ("" goes back to the count). "reading
    /// ..." is printed at once when `bytes` is large; other phases start the thread.
    void phase(const std::string& label, std::uint64_t bytes);

private:
    void loop();
    std::atomic<std::size_t> total_;
    bool enabled_;
    const char* unit_;
    std::atomic<std::size_t> done_{0};
    bool stop_ = false, shown_ = false, running_ = false;
    std::mutex m_;
    std::condition_variable cv_;
    std::thread thread_;
    std::string label_;
};

}  // namespace meshpost::cli
