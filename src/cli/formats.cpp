// SPDX-License-Identifier: Apache-2.0
#include "cli/formats.h"

#include <algorithm>
#include <cctype>

namespace meshpost::cli {
namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

}  // namespace

std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
        for (std::size_t j = 1; j <= b.size(); ++j) {
            d[i][j] = std::min(
                {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
        }
    return d[a.size()][b.size()];
}

namespace {

const FormatName* find(const std::string& s) {
    const std::string l = lower(s);
    for (const FormatName& n : format_names())
        if (l == n.name) return &n;
    return nullptr;
}

}  // namespace

std::string known_format_list() {
    std::string out;
    for (const FormatName& n : format_names()) {
        if (!n.what) break;
        if (!out.empty()) out += ", ";
        out += n.name;
    }
    return out;
}

std::string did_you_mean(const std::string& s, const std::vector<std::string>& candidates) {
    std::string best;
    std::size_t best_d = ~std::size_t{0};
    const std::string l = lower(s);
    for (const std::string& c : candidates) {
        const std::size_t d = edit_distance(l, c);
        if (d < best_d) best_d = d, best = c;
    }
    // A typo: at most a third of the letters wrong (and at least one may be).
    const std::size_t allowed = std::max<std::size_t>(1, (l.size() + 2) / 3);
    return best_d <= allowed ? best : std::string{};
}

Result<Format> parse_format_option(const std::string& name, const char* option) {
    if (name.empty()) return Format::Auto;
    if (const FormatName* n = find(name)) return n->format;
    std::vector<std::string> all;
    for (const FormatName& n : format_names()) all.push_back(n.name);
    std::string msg = std::string(option) + ": unknown format '" + name + "'";
    if (const std::string near = did_you_mean(name, all); !near.empty())
        msg += " (did you mean '" + near + "'?)";
    msg += "; known formats: " + known_format_list();
    return make_error(ErrorCode::Usage, msg);
}

Format parse_format(const std::string& s) {
    const FormatName* n = find(s);
    return n ? n->format : Format::Auto;
}

bool is_gzip_name(const std::string& name) {
    const std::string l = lower(name);
    for (const char* ext : {".gz", ".wrz", ".x3dz", ".x3dvz"})
        if (l.ends_with(ext)) return true;
    if (const FormatName* n = find(l)) return n->gzip;
    return false;
}

std::string extension_for(const std::string& to_name, Format f) {
    if (const FormatName* n = find(to_name); n && n->format == f && n->what) return n->name;
    if (const FormatName* n = find(to_name); n && n->gzip) return lower(to_name);
    switch (f) {
        case Format::Vrml:
            return "wrl";
        default:
            return to_string(f);
    }
}

}  // namespace meshpost::cli
