// SPDX-License-Identifier: Apache-2.0
#include "io/x3d/kept_names.h"

#include <algorithm>
#include <cctype>
#include <deque>
#include <optional>

#include "io/x3d/vrml_tokenizer.h"

namespace meshpost::detail {
namespace {

// A name in the text: where it is and what it says.
struct Name {
    std::size_t offset = 0, length = 0;
    std::string text;
};

// What the names of kept text do, in text order.
struct Event {
    enum class Kind : std::uint8_t { Open, Close, Def, Use, Route, Import, Export } kind;
    Name a, b;                         // Def/Use/Export: a; Route: from, to; Import: inline, AS
    std::string from_field, to_field;  // Route
    std::size_t begin = 0, end = 0;    // Route: the statement; Import: end of its last name
    bool has_as = false;               // Import: `AS name` given (else b is the imported name)
};

Name name_of(const Token& t) { return {t.offset, t.text.size(), t.text}; }

// VRML97 / X3D classic. nullopt if the text does not tokenize. Tokens are looked at
// through a window of the next eight (the longest statement, a ROUTE), so memory follows
// the events, not the text.
std::optional<std::vector<Event>> classic_events(std::string_view text) {
    const ReadContext ctx{"kept", {}, nullptr, nullptr};
    Tokenizer tok(text, ctx);
    std::deque<Token> t;  // t[0] is the current token
    bool failed = false;
    auto fill = [&](std::size_t n) {  // at least n tokens in t, unless the text ends
        while (t.size() < n && !failed) {
            if (!tok.advance()) {
                failed = true;
                break;
            }
            if (tok.current().kind == TokenKind::End) break;
            t.push_back(tok.current());
        }
        return t.size() >= n;
    };
    auto drop = [&](std::size_t n) {
        for (std::size_t k = 0; k < n && !t.empty(); ++k) t.pop_front();
    };
    std::vector<Event> out;
    enum class Open : std::uint8_t { Plain, Interface, Body };
    std::vector<Open> open;
    bool body_next = false;  // a PROTO's interface closed: its body comes next
    auto id = [&](std::size_t k) { return fill(k + 1) && t[k].kind == TokenKind::Identifier; };
    auto kind_at = [&](std::size_t k, TokenKind kind) { return fill(k + 1) && t[k].kind == kind; };
    auto word = [&](std::size_t k, std::string_view w) { return fill(k + 1) && t[k].is(w); };
    while (fill(1)) {
        const Token w = t.front();
        std::size_t used = 1;
        if (w.kind == TokenKind::LBracket || w.kind == TokenKind::LBrace) {
            open.push_back(body_next && w.kind == TokenKind::LBrace ? Open::Body : Open::Plain);
            body_next = false;
        } else if (w.kind == TokenKind::RBracket || w.kind == TokenKind::RBrace) {
            if (!open.empty()) {
                const Open o = open.back();
                open.pop_back();
                if (o == Open::Interface) body_next = true;
                if (o == Open::Body)
                    out.push_back({Event::Kind::Close, {}, {}, {}, {}, 0, 0, false});
            }
        } else if (w.kind != TokenKind::Identifier) {
            // a value
        } else if (w.is("PROTO") && id(1) && kind_at(2, TokenKind::LBracket)) {
            out.push_back({Event::Kind::Open, {}, {}, {}, {}, 0, 0, false});
            open.push_back(Open::Interface);
            used = 3;
        } else if ((w.is("DEF") || w.is("USE")) && id(1)) {
            out.push_back({w.is("DEF") ? Event::Kind::Def : Event::Kind::Use,
                           name_of(t[1]),
                           {},
                           {},
                           {},
                           0,
                           0,
                           false});
            used = 2;
        } else if (w.is("ROUTE") && id(1) && kind_at(2, TokenKind::Period) && id(3) &&
                   word(4, "TO") && id(5) && kind_at(6, TokenKind::Period) && id(7)) {
            out.push_back({Event::Kind::Route, name_of(t[1]), name_of(t[5]), t[3].text, t[7].text,
                           w.offset, t[7].end(), false});
            used = 8;
        } else if (w.is("IMPORT") && id(1) && kind_at(2, TokenKind::Period) && id(3)) {
            const bool as = word(4, "AS") && id(5);
            const Token& n = t[as ? 5 : 3];
            out.push_back(
                {Event::Kind::Import, name_of(t[1]), name_of(n), {}, {}, w.offset, n.end(), as});
            used = as ? 6 : 4;
        } else if (w.is("EXPORT") && id(1)) {
            out.push_back({Event::Kind::Export, name_of(t[1]), {}, {}, {}, 0, 0, false});
            used = 2;
        }
        drop(used);
    }
    if (failed) return std::nullopt;
    return out;
}

bool xml_name_char(char c) {
    return !std::isspace(static_cast<unsigned char>(c)) && c != '=' && c != '/' && c != '>' &&
           c != '<' && c != '\'' && c != '"';
}

// X3D XML elements. nullopt if a tag does not end.
std::optional<std::vector<Event>> xml_events(std::string_view text) {
    std::vector<Event> out;
    std::size_t i = 0;
    auto skip_past = [&](std::string_view end) {
        const std::size_t e = text.find(end, i);
        i = e == std::string_view::npos ? text.size() : e + end.size();
        return e != std::string_view::npos;
    };
    while (i < text.size()) {
        const std::size_t lt = text.find('<', i);
        if (lt == std::string_view::npos) break;
        i = lt;
        const std::string_view rest = text.substr(i);
        if (rest.starts_with("<!--")) {
            if (!skip_past("-->")) return std::nullopt;
            continue;
        }
        if (rest.starts_with("<![CDATA[")) {
            if (!skip_past("]]>")) return std::nullopt;
            continue;
        }
        if (rest.starts_with("<?") || rest.starts_with("<!")) {
            if (!skip_past(">")) return std::nullopt;
            continue;
        }
        if (rest.starts_with("</")) {
            std::size_t e = i + 2;
            while (e < text.size() && xml_name_char(text[e])) ++e;
            if (text.substr(i + 2, e - i - 2) == "ProtoDeclare")
                out.push_back({Event::Kind::Close, {}, {}, {}, {}, 0, 0, false});
            if (!skip_past(">")) return std::nullopt;
            continue;
        }
        // A start tag: its name and attributes.
        std::size_t p = i + 1;
        while (p < text.size() && xml_name_char(text[p])) ++p;
        const std::string_view element = text.substr(i + 1, p - i - 1);
        std::map<std::string, Name, std::less<>> attributes;
        bool closed = false, ended = false;
        while (p < text.size()) {
            const char c = text[p];
            if (std::isspace(static_cast<unsigned char>(c))) {
                ++p;
                continue;
            }
            if (c == '>') {
                ended = true;
                ++p;
                break;
            }
            if (c == '/' && p + 1 < text.size() && text[p + 1] == '>') {
                ended = closed = true;
                p += 2;
                break;
            }
            const std::size_t a = p;
            while (p < text.size() && xml_name_char(text[p])) ++p;
            const std::string attribute(text.substr(a, p - a));
            while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
            if (p >= text.size() || text[p] != '=') {
                if (p == a) ++p;  // a stray character
                continue;
            }
            ++p;
            while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
            if (p >= text.size() || (text[p] != '\'' && text[p] != '"')) return std::nullopt;
            const std::size_t e = text.find(text[p], p + 1);
            if (e == std::string_view::npos) return std::nullopt;
            attributes[attribute] = {p + 1, e - p - 1, std::string(text.substr(p + 1, e - p - 1))};
            p = e + 1;
        }
        if (!ended) return std::nullopt;
        const std::size_t tag_begin = i;
        i = p;
        auto attr = [&](std::string_view n) -> const Name* {
            const auto it = attributes.find(n);
            return it != attributes.end() ? &it->second : nullptr;
        };
        if (element == "ProtoDeclare" && !closed) {
            out.push_back({Event::Kind::Open, {}, {}, {}, {}, 0, 0, false});
            continue;
        }
        if (element == "ROUTE") {
            const Name *from = attr("fromNode"), *to = attr("toNode");
            if (!closed) {
                const std::size_t e = text.find("</ROUTE>", i);
                if (e != std::string_view::npos) i = e + 8;
            }
            if (from && to) {
                const Name *ff = attr("fromField"), *tf = attr("toField");
                out.push_back({Event::Kind::Route, *from, *to, ff ? ff->text : std::string(),
                               tf ? tf->text : std::string(), tag_begin, i, false});
            }
            continue;
        }
        if (element == "IMPORT") {
            const Name *inl = attr("inlineDEF"), *as = attr("AS"), *imported = attr("importedDEF");
            if (inl && (as || imported))
                out.push_back({Event::Kind::Import,
                               *inl,
                               as ? *as : *imported,
                               {},
                               {},
                               tag_begin,
                               i,
                               as != nullptr});
            continue;
        }
        if (element == "EXPORT") {
            if (const Name* local = attr("localDEF"))
                out.push_back({Event::Kind::Export, *local, {}, {}, {}, 0, 0, false});
            continue;
        }
        if (const Name* d = attr("DEF"))
            out.push_back({Event::Kind::Def, *d, {}, {}, {}, 0, 0, false});
        if (const Name* u = attr("USE"))
            out.push_back({Event::Kind::Use, *u, {}, {}, {}, 0, 0, false});
    }
    return out;
}

std::string route_words(const Event& e) {
    return "ROUTE " + e.a.text + "." + e.from_field + " TO " + e.b.text + "." + e.to_field;
}

// One PROTO body's names.
struct ProtoScope {
    std::set<std::string, std::less<>> all;      // every DEF of the body (input names)
    std::set<std::string, std::less<>> defined;  // written so far (output names)
    std::map<std::string, std::string, std::less<>> current;
};

struct Edit {
    std::size_t offset, length;
    std::string with;
};

}  // namespace

std::string OutputNames::output_name(std::string_view input) const {
    const auto it = current.find(input);
    return it != current.end() ? it->second : std::string(input);
}

std::string OutputNames::fresh(std::string_view base) {
    std::string n;
    for (int k = 2;; ++k) {
        n = std::string(base) + "_" + std::to_string(k);
        if (!reserved.count(n) && !defined.count(n)) break;
    }
    reserved.insert(n);
    return n;
}

KeptText rewrite_kept_names(std::string_view text, bool xml, OutputNames& names) {
    KeptText out;
    const auto events = xml ? xml_events(text) : classic_events(text);
    if (!events) {
        out.text = std::string(text);
        return out;
    }
    // The DEFs of each PROTO body, before its ROUTEs are judged (one may come first).
    std::vector<ProtoScope> scopes;
    {
        std::vector<std::size_t> open;
        for (const Event& e : *events) {
            if (e.kind == Event::Kind::Open) {
                open.push_back(scopes.size());
                scopes.emplace_back();
            } else if (e.kind == Event::Kind::Close && !open.empty()) {
                open.pop_back();
            } else if (e.kind == Event::Kind::Def && !open.empty()) {
                scopes[open.back()].all.insert(e.a.text);
            }
        }
    }
    std::vector<Edit> edits;
    auto rename = [&](const Name& n, const std::string& to) {
        if (to != n.text) edits.push_back({n.offset, n.length, to});
    };
    std::vector<std::size_t> open;  // indices into scopes
    std::size_t next_scope = 0;
    for (const Event& e : *events) {
        ProtoScope* scope = open.empty() ? nullptr : &scopes[open.back()];
        switch (e.kind) {
            case Event::Kind::Open:
                open.push_back(next_scope++);
                break;
            case Event::Kind::Close:
                if (!open.empty()) open.pop_back();
                break;
            case Event::Kind::Def:
            case Event::Kind::Import: {
                const Name& n = e.kind == Event::Kind::Def ? e.a : e.b;
                if (e.kind == Event::Kind::Import && !scope)
                    rename(e.a, names.output_name(e.a.text));
                std::string to = n.text;
                if (scope) {
                    if (scope->defined.count(to)) {
                        for (int k = 2;; ++k) {
                            to = n.text + "_" + std::to_string(k);
                            if (!scope->defined.count(to) && !scope->all.count(to)) break;
                        }
                    }
                    scope->defined.insert(to);
                    scope->current[n.text] = to;
                } else {
                    if (names.defined.count(to)) to = names.fresh(n.text);
                    names.reserved.insert(to);
                    names.defined.insert(to);
                    names.current[n.text] = to;
                }
                if (to == n.text) break;
                if (e.kind == Event::Kind::Import && !e.has_as && xml)
                    edits.push_back({n.offset + n.length + 1, 0, " AS='" + to + "'"});
                else if (e.kind == Event::Kind::Import && !e.has_as)
                    edits.push_back({e.end, 0, " AS " + to});
                else
                    rename(n, to);
                break;
            }
            case Event::Kind::Use:
            case Event::Kind::Export:
                if (scope) {
                    const auto it = scope->current.find(e.a.text);
                    if (it != scope->current.end()) rename(e.a, it->second);
                } else {
                    rename(e.a, names.output_name(e.a.text));
                }
                break;
            case Event::Kind::Route: {
                std::string to[2];
                bool found[2];
                const Name* side[2] = {&e.a, &e.b};
                for (int s = 0; s < 2; ++s) {
                    const std::string& n = side[s]->text;
                    if (scope) {
                        const auto it = scope->current.find(n);
                        found[s] = it != scope->current.end() || scope->all.count(n);
                        to[s] = it != scope->current.end() ? it->second : n;
                    } else {
                        to[s] = names.output_name(n);
                        found[s] = names.defined.count(to[s]) != 0;
                    }
                }
                if (found[0] && found[1]) {
                    rename(e.a, to[0]);
                    rename(e.b, to[1]);
                    break;
                }
                // Cut the statement, and the white space before it on its line.
                std::size_t b = e.begin;
                while (b > 0 && (text[b - 1] == ' ' || text[b - 1] == '\t')) --b;
                edits.push_back({b, e.end - b, {}});
                if (scope)
                    out.dropped.push_back(route_words(e));
                else
                    out.unresolved.emplace_back(text.substr(e.begin, e.end - e.begin));
                break;
            }
        }
    }
    std::sort(edits.begin(), edits.end(),
              [](const Edit& x, const Edit& y) { return x.offset < y.offset; });
    std::size_t at = 0;
    for (const Edit& d : edits) {
        if (d.offset < at) continue;  // inside a cut
        out.text.append(text, at, d.offset - at);
        out.text += d.with;
        at = d.offset + d.length;
    }
    out.text.append(text, at, std::string_view::npos);
    return out;
}

void note_kept_defs(std::string_view text, std::set<std::string, std::less<>>& into) {
    for (std::size_t i = text.find("DEF"); i != std::string_view::npos;
         i = text.find("DEF", i + 3)) {
        if (i > 0 && !std::isspace(static_cast<unsigned char>(text[i - 1]))) continue;
        std::size_t p = i + 3;
        while (p < text.size() && (text[p] == ' ' || text[p] == '\t' || text[p] == '\n' ||
                                   text[p] == '\r' || text[p] == '=' || text[p] == ','))
            ++p;
        char quote = 0;
        if (p < text.size() && (text[p] == '\'' || text[p] == '"')) quote = text[p++];
        std::size_t e = p;
        while (e < text.size() && !std::isspace(static_cast<unsigned char>(text[e])) &&
               text[e] != '{' && text[e] != quote && text[e] != '}')
            ++e;
        if (e > p) into.insert(std::string(text.substr(p, e - p)));
    }
}

std::string describe_route(std::string_view text, bool xml) {
    const auto events = xml ? xml_events(text) : classic_events(text);
    if (!events) return {};
    for (const Event& e : *events)
        if (e.kind == Event::Kind::Route) return route_words(e);
    return {};
}

}  // namespace meshpost::detail
