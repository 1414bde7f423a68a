// SPDX-License-Identifier: Apache-2.0
#include "cli/options.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

namespace meshpost::cli {

std::vector<double> parse_number_list(std::string_view text, char sep, const char* option) {
    std::vector<double> out;
    if (text.empty()) return out;
    auto is_blank = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
    while (true) {
        const std::size_t end = std::min(text.find(sep), text.size());
        std::string_view item = text.substr(0, end);
        while (!item.empty() && is_blank(item.front())) item.remove_prefix(1);
        while (!item.empty() && is_blank(item.back())) item.remove_suffix(1);
        std::string_view digits = item;
        if (digits.size() > 1 && digits.front() == '+') digits.remove_prefix(1);
        double v = 0;
        const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
        if (digits.empty() || ec != std::errc{} || ptr != digits.data() + digits.size())
            throw CLI::ValidationError(option, "'" + std::string(item) + "' is not a number");
        out.push_back(v);
        if (end == text.size()) break;
        text.remove_prefix(end + 1);
    }
    return out;
}

std::optional<std::string> check_thresholds(const std::vector<double>& t, int verbosity) {
    for (const double v : t) {
        if (!std::isfinite(v) || v < -1.0) {
            std::ostringstream os;
            os << "--thresholds " << v << " is not in [-1, 1] (n1.n2 of an edge's faces is never "
               << "below -1, so no edge would be split)";
            return os.str();
        }
        if (v > 1.0 && verbosity >= 0)
            std::cerr << "meshpost: warning: --thresholds " << v
                      << " is above 1: every edge of that level is split (as with --uniform, "
                         "but by the rules chosen)\n";
    }
    return std::nullopt;
}

}  // namespace meshpost::cli
