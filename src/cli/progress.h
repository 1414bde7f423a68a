// A progress line on stderr (only when it is a terminal and the work lasts over a
// second): files in batch mode, refinement levels for a single file. Its thread
// starts with start(), or with the first count, so that it is not running while
// the file is decoded (decoders fork, see io/decode_guard.h).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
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
};

}  // namespace meshpost::cli
