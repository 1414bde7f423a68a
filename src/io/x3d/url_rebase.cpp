// SPDX-License-Identifier: Apache-2.0
#include "io/x3d/url_rebase.h"

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "io/formats.h"
#include "io/x3d/vrml_tokenizer.h"

namespace meshpost::detail {
namespace fs = std::filesystem;

namespace {

bool has_scheme(std::string_view u) {
    // RFC 3986 scheme ":" (two letters at least, so that a drive letter is no scheme).
    std::size_t i = 0;
    while (i < u.size() && (std::isalnum(static_cast<unsigned char>(u[i])) || u[i] == '+' ||
                            u[i] == '-' || u[i] == '.'))
        ++i;
    return i >= 2 && i < u.size() && u[i] == ':' && std::isalpha(static_cast<unsigned char>(u[0]));
}

bool is_url_field(std::string_view f) { return f == "url" || (f.size() > 3 && f.ends_with("Url")); }

struct Edit {
    std::size_t offset, length;
    std::string text;
};

std::string classic_quoted(std::string_view s) {
    std::string q = "\"";
    for (const char c : s) {
        if (c == '"' || c == '\\') q.push_back('\\');
        q.push_back(c);
    }
    return q + "\"";
}

void apply(std::string& text, std::vector<Edit>& edits) {
    std::sort(edits.begin(), edits.end(),
              [](const Edit& a, const Edit& b) { return a.offset > b.offset; });
    for (const Edit& e : edits) text.replace(e.offset, e.length, e.text);
}

// Classic text: the strings after `url` (or `*Url`) and after an EXTERNPROTO interface.
bool rebase_classic(std::string& text, const fs::path& from, const fs::path& to,
                    std::size_t& changed, std::vector<std::string>* missing) {
    const ReadContext ctx{"url", {}, nullptr, nullptr};
    Tokenizer tok(text, ctx);
    std::vector<Edit> edits;
    auto strings = [&]() -> bool {
        auto one = [&]() {
            const Token& t = tok.current();
            const std::string url = decode_string(t);
            const std::string moved = rebase_url(url, from, to, missing);
            if (moved != url) {
                edits.push_back({t.offset, t.text.size(), classic_quoted(moved)});
                ++changed;
            }
        };
        if (tok.current().kind == TokenKind::String) {
            one();
            return static_cast<bool>(tok.advance());
        }
        if (tok.current().kind != TokenKind::LBracket) return true;  // IS, a node, ...
        if (!tok.advance()) return false;
        while (tok.current().kind == TokenKind::String) {
            one();
            if (!tok.advance()) return false;
        }
        return true;
    };
    if (!tok.advance()) return false;
    int bracket_depth = 0;
    bool externproto = false;
    while (tok.current().kind != TokenKind::End) {
        const Token& t = tok.current();
        if (t.is("EXTERNPROTO")) {
            externproto = true;
            bracket_depth = 0;
        } else if (t.kind == TokenKind::LBracket) {
            ++bracket_depth;
        } else if (t.kind == TokenKind::RBracket) {
            if (--bracket_depth == 0 && externproto) {
                externproto = false;
                if (!tok.advance() || !strings()) return false;
                continue;
            }
        } else if (t.kind == TokenKind::Identifier && is_url_field(t.text)) {
            if (!tok.advance() || !strings()) return false;
            continue;
        }
        if (!tok.advance()) return false;
    }
    apply(text, edits);
    return true;
}

// XML text: url='"a.wrl" "b.wrl"', url="&quot;a&quot;", or url='a.wrl'.
void rebase_xml(std::string& text, const fs::path& from, const fs::path& to, std::size_t& changed,
                std::vector<std::string>* missing) {
    std::vector<Edit> edits;
    std::size_t i = 0;
    while ((i = text.find("rl", i)) != std::string::npos) {
        const std::size_t name_end = i + 2;
        std::size_t name_start = i;
        while (name_start > 0 && std::isalpha(static_cast<unsigned char>(text[name_start - 1])))
            --name_start;
        i = name_end;
        const std::string_view name(text.data() + name_start, name_end - name_start);
        if (!is_url_field(name) || name_start == 0 ||
            !std::isspace(static_cast<unsigned char>(text[name_start - 1])))
            continue;
        std::size_t p = name_end;
        while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
        if (p >= text.size() || text[p] != '=') continue;
        ++p;
        while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
        if (p >= text.size() || (text[p] != '\'' && text[p] != '"')) continue;
        const char q = text[p];
        const std::size_t vstart = p + 1, vend = text.find(q, vstart);
        if (vend == std::string::npos) return;
        const std::string_view value(text.data() + vstart, vend - vstart);
        const std::string_view inner = q == '\'' ? "\"" : "&quot;";
        if (value.find(inner) == std::string_view::npos) {
            const std::string url(value);
            const std::string moved = rebase_url(url, from, to, missing);
            if (moved != url) {
                edits.push_back({vstart, value.size(), moved});
                ++changed;
            }
        } else {
            std::size_t k = 0;
            while ((k = value.find(inner, k)) != std::string_view::npos) {
                const std::size_t s = k + inner.size();
                const std::size_t e = value.find(inner, s);
                if (e == std::string_view::npos) break;
                const std::string url(value.substr(s, e - s));
                const std::string moved = rebase_url(url, from, to, missing);
                if (moved != url) {
                    edits.push_back({vstart + s, e - s, moved});
                    ++changed;
                }
                k = e + inner.size();
            }
        }
        i = vend + 1;
    }
    apply(text, edits);
}

fs::path directory_of(const fs::path& file) {
    std::error_code ec;
    const fs::path cwd = fs::current_path(ec);
    if (file == "-" || file.empty()) return cwd;
    return fs::absolute(file, ec).lexically_normal().parent_path();
}

}  // namespace

std::string rebase_url(const std::string& url, const fs::path& from_dir, const fs::path& to_dir,
                       std::vector<std::string>* missing) {
    if (url.empty() || url[0] == '#' || url[0] == '/' || has_scheme(url)) return url;
    const std::size_t hash = url.find('#');
    const std::string path = url.substr(0, hash);
    const std::string fragment = hash == std::string::npos ? "" : url.substr(hash);
    const fs::path target = (from_dir / path).lexically_normal();
    std::error_code ec;
    if (!fs::exists(target, ec)) {
        // Nothing to point at: the URL is kept as written (and named in a warning).
        if (missing && std::find(missing->begin(), missing->end(), url) == missing->end())
            missing->push_back(url);
        return url;
    }
    const fs::path rel = target.lexically_relative(to_dir);
    if (rel.empty()) return url;
    return rel.generic_string() + fragment;
}

std::size_t rebase_urls(Scene& scene, const fs::path& input, const fs::path& output,
                        Diagnostics& diagnostics) {
    const fs::path from = directory_of(input), to = directory_of(output);
    if (from.empty() || to.empty() || from == to) return 0;
    std::size_t changed = 0;
    std::vector<std::string> failed, missing;
    auto text = [&](Verbatim& v, const Node& n) {
        if (v.syntax == Format::X3d) {
            rebase_xml(v.text, from, to, changed, &missing);
        } else if (!rebase_classic(v.text, from, to, changed, &missing)) {
            failed.push_back(std::string(type_name(n)) + (n.name.empty() ? "" : " " + n.name));
        }
    };
    for (Node& n : scene.nodes) {
        if (n.verbatim) text(*n.verbatim, n);
        if (n.extra_fields) text(*n.extra_fields, n);
    }
    for (Texture& t : scene.textures) {
        if (t.uri.empty() || !t.data.empty()) continue;
        const std::string moved = rebase_url(t.uri, from, to, &missing);
        if (moved != t.uri) {
            t.uri = moved;
            ++changed;
        }
    }
    if (changed)
        diagnostics.push_back(
            {Diagnostic::Kind::Note,
             std::to_string(changed) + (changed == 1 ? " relative URL" : " relative URLs") +
                 " rewritten to resolve from the output's directory " + to.string(),
             {}});
    if (!missing.empty()) {
        std::string names;
        for (std::size_t i = 0; i < missing.size() && i < 5; ++i)
            names += (i ? ", " : "") + missing[i];
        if (missing.size() > 5) names += ", ...";
        diagnostics.push_back(
            {Diagnostic::Kind::Warning,
             std::to_string(missing.size()) +
                 (missing.size() == 1
                      ? " relative URL names no file beside the input and is kept as written, "
                        "so it resolves from the output's directory instead: "
                      : " relative URLs name no file beside the input and are kept as written, "
                        "so they resolve from the output's directory instead: ") +
                 names,
             {}});
    }
    for (const std::string& f : failed)
        diagnostics.push_back({Diagnostic::Kind::Warning,
                               "the URLs of " + f +
                                   " are kept as written (its text could not be read); they "
                                   "resolve from the input's directory " +
                                   from.string(),
                               {}});
    return changed;
}

}  // namespace meshpost::detail
