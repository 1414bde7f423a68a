// SPDX-License-Identifier: Apache-2.0
#include "cli/progress.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>

namespace meshpost::cli {

Progress::Progress(std::size_t total, bool enabled, const char* unit, std::FILE* out)
    : total_(total), enabled_(enabled), unit_(unit), out_(out) {}

std::optional<std::uint64_t> Progress::bytes_written() {
    // "wchar: N" counts the bytes passed to write(2) and friends, page cache or not.
    std::FILE* f = std::fopen("/proc/self/io", "r");
    if (f == nullptr) return std::nullopt;
    char line[128];
    std::optional<std::uint64_t> n;
    while (std::fgets(line, sizeof line, f) != nullptr) {
        unsigned long long v = 0;
        if (std::sscanf(line, "wchar: %llu", &v) == 1) {
            n = v;
            break;
        }
    }
    std::fclose(f);
    return n;
}

void Progress::print(const std::string& text) {
    std::fprintf(out_, "\r\033[K%s", text.c_str());
    std::fflush(out_);
    shown_ = true;
    printed_ += text.size() + 4;  // also counted by /proc/self/io: not the output's bytes
}

Progress::~Progress() {
    {
        const std::lock_guard<std::mutex> lock(m_);
        stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (shown_) {
        std::fputs("\r\033[K", out_);
        std::fflush(out_);
    }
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
        char size[32];
        std::snprintf(size, sizeof size, " (%.1f MB)", double(bytes) / 1e6);
        const std::lock_guard<std::mutex> lock(m_);
        print(label + size);
        return;
    }
    const bool writing = label.rfind("writing ", 0) == 0;
    const std::optional<std::uint64_t> at = writing ? bytes_written() : std::nullopt;
    {
        const std::lock_guard<std::mutex> lock(m_);
        label_ = label;
        written_at_phase_ = at;
        printed_at_phase_ = printed_;
        phase_start_ = std::chrono::steady_clock::now();
        counting_ = false;
        counted_ = 0;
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
        const bool levels = unit_[0] == 'l';
        char text[96];
        if (!label_.empty()) {
            std::string line = label_;
            std::optional<std::uint64_t> written;
            bool encoded = counting_;  // the caller counts once the encoded bytes go out
            if (counting_) {
                written = counted_.load();
            } else if (written_at_phase_) {
                // Less this line's own bytes, which go through write(2) as well.
                const std::uint64_t ours = printed_ - printed_at_phase_;
                if (const auto now = bytes_written(); now && *now >= *written_at_phase_ + ours)
                    written = *now - *written_at_phase_ - ours;
                encoded = written && *written >= kEncodingBelow;
            }
            if (written && encoded) {
                std::snprintf(text, sizeof text, ": %.1f MB written", double(*written) / 1e6);
                line += text;
            } else if (written) {
                // Writers encode the whole file in memory first (GLB, Draco) and write it
                // at the end: a counter at 0.0 MB would look frozen, so say what happens.
                const auto s = std::chrono::duration_cast<std::chrono::seconds>(
                                   std::chrono::steady_clock::now() - phase_start_)
                                   .count();
                std::snprintf(text, sizeof text, ": encoding (%llds)", static_cast<long long>(s));
                line += text;
            }
            print(line);
        } else {
            // Levels: the one in progress (the bar shows those done); files: those done.
            const std::size_t shown = levels && d < t ? d + 1 : d;
            std::snprintf(text, sizeof text, "%s[%.*s%*s] %s %zu/%zu", levels ? "refining " : "",
                          fill, "##############################", width - fill, "",
                          levels ? "level" : "files", shown, t);
            print(text);
        }
        cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop_; });
    }
}

}  // namespace meshpost::cli
