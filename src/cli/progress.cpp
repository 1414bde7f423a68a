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

void Progress::loop() {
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

}  // namespace meshpost::cli
