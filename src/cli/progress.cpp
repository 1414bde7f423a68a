// SPDX-License-Identifier: Apache-2.0
#include "cli/progress.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace meshpost::cli {

Progress::Progress(std::size_t total, bool enabled, const char* unit)
    : total_(total), enabled_(enabled), unit_(unit) {}

Progress::~Progress() {
    {
        std::lock_guard<std::mutex> lock(m_);
        stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (shown_) std::fputs("\r\033[K", stderr);
}

void Progress::start() {
    if (!enabled_ || thread_.joinable()) return;
    std::unique_lock<std::mutex> lock(m_);
    thread_ = std::thread([this] { loop(); });
    // Return once the thread is set up and waiting, not while it allocates.
    cv_.wait(lock, [this] { return running_; });
}

void Progress::set_done(std::size_t n) {
    done_ = n;
    start();
}

void Progress::add_total(std::size_t n) {
    total_ += n;
    start();
}

void Progress::phase(const std::string& label, std::uint64_t bytes) {
    if (!enabled_) return;
    const bool reading = label.rfind("reading ", 0) == 0;
    if (reading) {
        // The thread may not run while the decoders fork: print it from here.
        if (bytes < (4u << 20)) return;
        std::fprintf(stderr, "\r\033[K%s (%.1f MB)", label.c_str(), bytes / 1e6);
        std::fflush(stderr);
        std::lock_guard<std::mutex> lock(m_);
        shown_ = true;
        return;
    }
    {
        std::lock_guard<std::mutex> lock(m_);
        label_ = label;
    }
    if (!label.empty()) start();
}

void Progress::loop() {
    std::unique_lock<std::mutex> lock(m_);
    running_ = true;
    cv_.notify_all();
    if (cv_.wait_for(lock, std::chrono::seconds(1), [this] { return stop_; })) return;
    while (!stop_) {
        const std::size_t d = done_, t = total_;
        const int width = 30;
        const int fill = t ? int(width * std::min(d, t) / t) : 0;
        if (!label_.empty())
            std::fprintf(stderr, "\r\033[K%s", label_.c_str());
        else
            std::fprintf(stderr, "\r\033[K[%.*s%*s] %s %zu/%zu", fill,
                         "##############################", width - fill, "",
                         unit_[0] == 'l' ? "level" : "files", d, t);
        std::fflush(stderr);
        shown_ = true;
        cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop_; });
    }
}

}  // namespace meshpost::cli
