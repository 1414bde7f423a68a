// SPDX-License-Identifier: Apache-2.0
// The VRML/X3D writer's DEF names: unique in every file it writes (DEF is an XML ID in
// X3D; a VRML reader warns of a name defined again), the input's names kept where they
// were unique, and its USEs and ROUTEs pointing at the node they meant.
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "io/x3d/corpus_files.h"
#include "io/x3d/vrml_test_helpers.h"
#include "io_helpers.h"

using namespace vrmltest;

namespace {

// A Transform and its Shape of one name (what OBJ and many exporters write), two
// Transforms of one name with a ROUTE into the second, and a shared Shape whose name an
// earlier Transform has.
constexpr std::string_view kCollisions = R"(#VRML V2.0 utf8
DEF a Transform {
  children DEF a Shape {
    appearance Appearance { material DEF m Material { diffuseColor 1 0 0 } }
    geometry IndexedFaceSet {
      coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0, 0 0 1 ] }
      coordIndex [ 0 1 2 -1 0 2 3 -1 0 3 1 -1 1 3 2 -1 ]
    }
  }
}
DEF b Transform { translation 2 0 0 children USE a }
DEF b Transform { translation 4 0 0 children USE a }
DEF s Transform { translation 0 3 0 }
DEF s Shape {
  geometry IndexedFaceSet {
    coord Coordinate { point [ 0 0 1, 1 0 1, 0 1 1 ] }
    coordIndex [ 0 1 2 -1 ]
  }
}
Transform { children USE s }
DEF T TimeSensor { loop TRUE cycleInterval 2 }
DEF P PositionInterpolator { key [ 0 1 ] keyValue [ 0 0 0, 0 1 0 ] }
ROUTE T.fraction_changed TO P.set_fraction
ROUTE P.value_changed TO b.set_translation
)";

// The DEF and USE names of a written file, in order.
struct Names {
    std::vector<std::string> defs;
    std::vector<std::pair<std::string, std::size_t>> uses;  // name, offset
    std::map<std::string, std::size_t> def_at;              // name -> offset of its DEF
};

// (A scan rather than std::regex: g++ 12's -Wmaybe-uninitialized fires inside
// <regex> in the sanitizer build, which builds with -Werror.)
Names names_in(const std::string& text, Format f) {
    Names n;
    auto word_start = [&](std::size_t at) {
        return at == 0 ||
               !(std::isalnum(static_cast<unsigned char>(text[at - 1])) || text[at - 1] == '_');
    };
    for (const char* key : {"DEF", "USE"}) {
        const bool is_def = key[0] == 'D';
        for (std::size_t at = text.find(key); at != std::string::npos;
             at = text.find(key, at + 3)) {
            if (!word_start(at)) continue;
            std::size_t p = at + 3;
            std::string name;
            if (f == Format::X3d) {
                if (p + 1 >= text.size() || text[p] != '=' ||
                    (text[p + 1] != '\'' && text[p + 1] != '"'))
                    continue;
                const char quote = text[p + 1];
                const std::size_t end = text.find(quote, p + 2);
                if (end == std::string::npos) continue;
                name = text.substr(p + 2, end - p - 2);
            } else {
                if (p >= text.size() || !std::isspace(static_cast<unsigned char>(text[p])))
                    continue;
                while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
                const std::size_t b = p;
                while (p < text.size() && !std::isspace(static_cast<unsigned char>(text[p])) &&
                       text[p] != '{' && (is_def || (text[p] != '}' && text[p] != ']')))
                    ++p;
                name = text.substr(b, p - b);
                if (name.empty()) continue;
            }
            if (is_def) {
                n.defs.push_back(name);
                n.def_at.emplace(name, at);
            } else {
                n.uses.emplace_back(name, at);
            }
        }
    }
    return n;
}

// Every DEF name once, every USE after its DEF, a re-read with no "defined again"
// warning, and (where installed) tovrmlx3d reads it without a warning.
void expect_unique_defs(const Scene& scene, const std::string& what) {
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        const std::string w = what + " as " + to_string(f);
        const auto text = encode(scene, f);
        ASSERT_TRUE(text) << w << ": " << text.error().to_string();
        const Names n = names_in(*text, f);
        const std::set<std::string> unique(n.defs.begin(), n.defs.end());
        EXPECT_EQ(unique.size(), n.defs.size()) << w << "\n" << *text;
        for (const auto& [name, at] : n.uses) {
            const auto d = n.def_at.find(name);
            ASSERT_NE(d, n.def_at.end()) << w << ": USE " << name << " has no DEF";
            EXPECT_LT(d->second, at) << w << ": USE " << name << " before its DEF";
        }
        const auto back = read_text(*text, "defs" + extension(f));
        ASSERT_TRUE(back) << w << ": " << back.error().to_string() << "\n" << *text;
        for (const Diagnostic& d : back->diagnostics)
            EXPECT_EQ(d.message.find("defined again"), std::string::npos)
                << w << ": " << d.to_string();
        if (have_program("tovrmlx3d")) {
            const fs::path file = fs::temp_directory_path() /
                                  ("meshpost_defs_" + std::to_string(::getpid()) + extension(f));
            std::ofstream(file, std::ios::binary) << *text;
            EXPECT_EQ(tovrmlx3d_stderr(file), "") << w << "\n" << *text;
            std::error_code ec;
            fs::remove(file, ec);
            fs::remove(file.string() + ".stderr", ec);
        }
    }
}

}  // namespace

TEST(VrmlWriterDefNames, ObjObjectNamingTransformAndShapeGetsTwoNames) {
    const auto r = read_scene(fixture("examples/knot.obj"));
    ASSERT_TRUE(r) << r.error().to_string();
    expect_unique_defs(r->scene, "knot.obj");
    const auto text = encode(r->scene, Format::X3d);
    ASSERT_TRUE(text);
    // The first keeps the input's name; the Shape that repeats it is named for its kind.
    EXPECT_NE(text->find("<Transform DEF='knot'>"), std::string::npos) << *text;
    EXPECT_NE(text->find("<Shape DEF='knot_shape'>"), std::string::npos) << *text;
}

TEST(VrmlWriterDefNames, InputCollisionsAreRenamedAndRoutesFollow) {
    const Decoded d = parsed(kCollisions, "collisions.wrl");
    expect_unique_defs(d.scene, "collisions.wrl");
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        const auto text = encode(d.scene, f);
        ASSERT_TRUE(text);
        const Names n = names_in(*text, f);
        // Unique input names are kept as they were.
        for (const char* kept : {"a", "b", "m", "s", "T", "P"})
            EXPECT_TRUE(n.def_at.count(kept)) << to_string(f) << ": " << kept << "\n" << *text;
        // The ROUTE meant the second b (the later DEF): it follows that node's new name.
        if (f == Format::X3d) {
            EXPECT_NE(text->find("toNode='b_node'"), std::string::npos) << *text;
            EXPECT_NE(text->find("fromNode='P'"), std::string::npos) << *text;
        } else {
            EXPECT_NE(text->find("ROUTE P.value_changed TO b_node.set_translation"),
                      std::string::npos)
                << *text;
            EXPECT_NE(text->find("ROUTE T.fraction_changed TO P.set_fraction"), std::string::npos)
                << *text;
        }
    }
}

TEST(VrmlWriterDefNames, RereadOfCollisionOutputKeepsTheGraph) {
    const Decoded d = parsed(kCollisions, "collisions.wrl");
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        const auto text = encode(d.scene, f);
        ASSERT_TRUE(text);
        const auto back = read_text(*text, "collisions" + extension(f));
        ASSERT_TRUE(back) << back.error().to_string();
        // Still two shapes, shared as before (USE kept pointing at the same nodes).
        EXPECT_EQ(back->scene.shapes.size(), d.scene.shapes.size()) << to_string(f);
        const auto again = encode(back->scene, f);
        ASSERT_TRUE(again);
        EXPECT_EQ(names_in(*again, f).defs, names_in(*text, f).defs)
            << to_string(f) << ": a second pass renames nothing\n"
            << *again;
    }
}

TEST(VrmlWriterDefNames, DefUseInstancingStaysUnique) {
    const auto r = read_fixture("wrl/def_use.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    expect_unique_defs(r->scene, "def_use.wrl");
    const auto text = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(text);
    for (const char* kept : {"DEF Part Transform", "DEF Tri Shape", "DEF Blue Material"})
        EXPECT_NE(text->find(kept), std::string::npos) << kept << "\n" << *text;
}

// x3dv -> x3d: a kept Shape whose geometry USEs a line set DEF'd in another kept Shape
// (JoeHAnimKick1a's orbit paths) was dropped ("cannot be written as x3d"): the converter
// did not know the USE'd node's type. PointSet and IndexedLineSet are written as their
// XML elements with their coord, color and index fields.
TEST(VrmlWriterDefNames, KeptUseOfNodeDefinedInEarlierKeptTextConvertsToXml) {
    constexpr std::string_view kLines = R"(#X3D V3.3 utf8
PROFILE Immersive
Shape { geometry PointSet { coord Coordinate { point [ 0 0 0, 1 0 0 ] } color Color { color [ 1 0 0, 0 1 0 ] } } }
Shape { geometry DEF L IndexedLineSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 -1 ] } }
Transform { translation 0 0 1 children Shape { geometry USE L } }
)";
    const Decoded d = parsed(kLines, "lines.x3dv");
    Diagnostics diagnostics;
    const auto text = encode(d.scene, Format::X3d, &diagnostics);
    ASSERT_TRUE(text) << text.error().to_string();
    for (const Diagnostic& x : diagnostics)
        EXPECT_EQ(x.message.find("cannot be written"), std::string::npos) << x.to_string();
    EXPECT_NE(text->find("<PointSet><Coordinate point='0 0 0 1 0 0'/><Color color='1 0 0 0 1 0'/>"),
              std::string::npos)
        << *text;
    EXPECT_NE(text->find("<IndexedLineSet DEF='L' coordIndex='0 1 2 -1'>"), std::string::npos)
        << *text;
    EXPECT_NE(text->find("<Shape><IndexedLineSet USE='L'/></Shape>"), std::string::npos) << *text;
    expect_unique_defs(d.scene, "lines.x3dv");
}

// The ROUTE losses of one output: the diagnostics that say ROUTEs were dropped.
std::vector<Diagnostic> route_losses(const Diagnostics& diagnostics) {
    std::vector<Diagnostic> out;
    for (const Diagnostic& d : diagnostics)
        if (d.message.find("output does not define") != std::string::npos) out.push_back(d);
    return out;
}

// .wrl -> .x3d drops the PROTO (not converted to XML) and its instance p1: the two ROUTEs
// into p1 named a node the output does not have (tovrmlx3d: "Route destination node name
// p1 not found"). They are dropped with one loss that counts them and places the first;
// the ROUTE between written nodes stays.
TEST(VrmlWriterRoutes, RoutesToDroppedNodesAreDroppedWithOneLoss) {
    constexpr std::string_view kDropped = R"(#VRML V2.0 utf8
PROTO P [ eventIn SFFloat s ] { Group { } }
DEF T TimeSensor { }
DEF p1 P { }
DEF S ScalarInterpolator { key [ 0 1 ] keyValue [ 0 1 ] }
ROUTE T.fraction_changed TO S.set_fraction
ROUTE S.value_changed TO p1.s
ROUTE T.fraction_changed TO p1.s
)";
    const Decoded d = parsed(kDropped, "dropped.wrl");
    Diagnostics diagnostics;
    const auto text = encode(d.scene, Format::X3d, &diagnostics);
    ASSERT_TRUE(text) << text.error().to_string();
    EXPECT_EQ(text->find("p1"), std::string::npos) << *text;
    EXPECT_NE(text->find("<ROUTE fromNode='T' fromField='fraction_changed' toNode='S' "
                         "toField='set_fraction'/>"),
              std::string::npos)
        << *text;
    const auto losses = route_losses(diagnostics);
    ASSERT_EQ(losses.size(), 1u);
    EXPECT_NE(losses[0].message.find("2 ROUTEs"), std::string::npos) << losses[0].message;
    EXPECT_NE(losses[0].message.find("ROUTE S.value_changed TO p1.s"), std::string::npos)
        << losses[0].message;
    EXPECT_EQ(losses[0].where.line, 7u);
    // In the classic encodings the PROTO is kept, and so are the ROUTEs, silently.
    for (const Format f : {Format::Vrml, Format::X3dv}) {
        Diagnostics dc;
        const auto classic = encode(d.scene, f, &dc);
        ASSERT_TRUE(classic);
        EXPECT_NE(classic->find("ROUTE T.fraction_changed TO p1.s"), std::string::npos) << *classic;
        EXPECT_TRUE(route_losses(dc).empty());
    }
}

// X3D -> VRML97 drops the IMPORT (VRML97 has none): the ROUTE to the imported name goes
// with it, with the loss; X3D outputs keep both.
TEST(VrmlWriterRoutes, RouteToImportedNodeGoesWithTheImport) {
    constexpr std::string_view kImport = R"(#X3D V3.3 utf8
PROFILE Immersive
DEF PI PositionInterpolator { key [ 0 1 ] keyValue [ 0 0 0, 1 0 0 ] }
DEF IN Inline { url "box.x3dv" }
IMPORT IN.BOX AS B
ROUTE PI.value_changed TO B.set_translation
)";
    const Decoded d = parsed(kImport, "import.x3dv");
    Diagnostics diagnostics;
    const auto wrl = encode(d.scene, Format::Vrml, &diagnostics);
    ASSERT_TRUE(wrl);
    EXPECT_EQ(wrl->find("ROUTE"), std::string::npos) << *wrl;
    EXPECT_EQ(route_losses(diagnostics).size(), 1u);
    for (const Format f : {Format::X3dv, Format::X3d}) {
        Diagnostics dx;
        const auto x = encode(d.scene, f, &dx);
        ASSERT_TRUE(x);
        EXPECT_NE(x->find(f == Format::X3d ? "toNode='B'" : "TO B.set_translation"),
                  std::string::npos)
            << *x;
        EXPECT_TRUE(route_losses(dx).empty()) << to_string(f);
    }
}

// A ROUTE before the DEFs it names (X3D XML allows it anywhere in the scene) is written
// after them, at the end of the scene, not dropped.
TEST(VrmlWriterRoutes, RouteBeforeItsNodesIsWrittenAfterThem) {
    constexpr std::string_view kForward = R"(<?xml version="1.0" encoding="UTF-8"?>
<X3D profile='Immersive' version='3.3'><Scene>
<ROUTE fromNode='T' fromField='fraction_changed' toNode='S' toField='set_fraction'/>
<TimeSensor DEF='T'/>
<ScalarInterpolator DEF='S' key='0 1' keyValue='0 1'/>
</Scene></X3D>
)";
    const Decoded d = parsed(kForward, "forward.x3d");
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        Diagnostics diagnostics;
        const auto text = encode(d.scene, f, &diagnostics);
        ASSERT_TRUE(text);
        const std::size_t route = text->find("ROUTE");
        ASSERT_NE(route, std::string::npos) << to_string(f) << "\n" << *text;
        EXPECT_GT(route, text->find("ScalarInterpolator")) << *text;
        EXPECT_TRUE(route_losses(diagnostics).empty()) << to_string(f);
    }
}

// A name DEF'd twice in kept text (legal VRML97: the later wins; JoeHAnimKick1a has two
// `ballView`, OpenHRP sample1 two `ARM_APP7`): the second is renamed, and the USEs and
// ROUTEs after it follow it. A PROTO body is its own scope: its DEFs do not collide with
// the file's, and a name twice inside it is renamed there.
TEST(VrmlWriterDefNames, KeptTextDefinedAgainIsRenamedInItsScope) {
    constexpr std::string_view kAgain = R"(#VRML V2.0 utf8
PROTO Q [ ] { DEF V Viewpoint { } DEF V Viewpoint { description "inner" } }
DEF V Viewpoint { description "a" }
DEF T TimeSensor { }
ROUTE V.bindTime TO T.set_startTime
DEF V Viewpoint { description "b" }
ROUTE V.bindTime TO T.set_startTime
Switch { choice [ USE V ] }
)";
    const Decoded d = parsed(kAgain, "again.wrl");
    for (const Format f : {Format::Vrml, Format::X3dv}) {
        const auto text = encode(d.scene, f);
        ASSERT_TRUE(text);
        EXPECT_NE(text->find("{ DEF V Viewpoint { } DEF V_2 Viewpoint { description \"inner\" } }"),
                  std::string::npos)
            << *text;
        EXPECT_NE(text->find("DEF V Viewpoint { description \"a\" }"), std::string::npos) << *text;
        EXPECT_NE(text->find("DEF V_2 Viewpoint { description \"b\" }"), std::string::npos)
            << *text;
        const std::size_t first = text->find("ROUTE V.bindTime TO T.set_startTime");
        EXPECT_NE(first, std::string::npos) << *text;
        EXPECT_NE(text->find("ROUTE V_2.bindTime TO T.set_startTime", first), std::string::npos)
            << *text;
        EXPECT_NE(text->find("USE V_2"), std::string::npos) << *text;
    }
    const auto xml = encode(d.scene, Format::X3d);
    ASSERT_TRUE(xml);
    EXPECT_NE(xml->find("<Viewpoint DEF='V_2' description='b'/>"), std::string::npos) << *xml;
    EXPECT_NE(xml->find("fromNode='V_2'"), std::string::npos) << *xml;
    EXPECT_NE(xml->find("USE='V_2'"), std::string::npos) << *xml;
}

// ---- The corpus: every output's DEFs unique in their scope, its ROUTEs naming DEFs -----
//
// For every well-formed file of ../shared/models (corpus_files.h) and every output
// encoding, `meshpost convert` writes a file whose DEF names are unique in each scope (the
// file, each PROTO body), whose ROUTEs name nodes DEF'd (or IMPORTed) before them in their
// scope (anywhere in it, in a PROTO body), with at most one warning for the ROUTEs it
// dropped; and tovrmlx3d, where installed, raises no ROUTE warning the input does not.

namespace {

// One scope of a written file: its DEF names in order, and its ROUTEs whose nodes are not
// defined where the ROUTE stands (top scope) or anywhere in the scope (PROTO body).
struct ScopeNames {
    std::vector<std::string> defs;
    std::vector<std::string> dangling;  // "ROUTE a TO b"
};

struct FileNames {
    std::vector<ScopeNames> scopes;  // [0] the file's own scope
};

// A PROTO body's ROUTEs are judged when it closes, against all its DEFs.
struct OpenScope {
    ScopeNames names;
    std::set<std::string> defined;
    std::vector<std::pair<std::string, std::string>> routes;
    bool proto = false;
};

void close_scope(OpenScope& s, FileNames& out) {
    for (const auto& [a, b] : s.routes)
        if (!s.defined.count(a) || !s.defined.count(b))
            s.names.dangling.push_back("ROUTE " + a + " TO " + b);
    out.scopes.push_back(std::move(s.names));
}

void route_in(OpenScope& s, const std::string& a, const std::string& b) {
    if (s.proto)
        s.routes.emplace_back(a, b);
    else if (!s.defined.count(a) || !s.defined.count(b))
        s.names.dangling.push_back("ROUTE " + a + " TO " + b);
}

void def_in(OpenScope& s, const std::string& name) {
    s.names.defs.push_back(name);
    s.defined.insert(name);
}

// Classic: words outside comments and strings; PROTO name [ ... ] { ... } is a scope.
FileNames classic_names(const std::string& t) {
    std::vector<std::string> w;
    for (std::size_t i = 0; i < t.size();) {
        const char c = t[i];
        if (c == '#') {
            i = std::min(t.size(), t.find('\n', i));
        } else if (c == '"') {
            for (++i; i < t.size() && t[i] != '"'; ++i)
                if (t[i] == '\\') ++i;
            ++i;
        } else if (c == '{' || c == '}' || c == '[' || c == ']') {
            w.emplace_back(1, c);
            ++i;
        } else if (std::isspace(static_cast<unsigned char>(c)) || c == ',') {
            ++i;
        } else {
            const std::size_t b = i;
            while (i < t.size() && !std::isspace(static_cast<unsigned char>(t[i])) &&
                   std::string_view("{}[],\"#").find(t[i]) == std::string_view::npos)
                ++i;
            w.push_back(t.substr(b, i - b));
        }
    }
    FileNames out;
    std::vector<OpenScope> open(1);
    std::vector<char> brackets;  // 'p' plain, 'i' a PROTO interface, 'b' a PROTO body
    int pending = 0;             // after PROTO name: 2 = interface next, 1 = body next
    auto node = [](const std::string& s) { return s.substr(0, s.find('.')); };
    for (std::size_t k = 0; k < w.size(); ++k) {
        const std::string& x = w[k];
        if (x == "PROTO") {
            open.emplace_back().proto = true;
            pending = 2;
            ++k;
        } else if (x == "[" || x == "{") {
            brackets.push_back(pending == 2 && x == "["   ? 'i'
                               : pending == 1 && x == "{" ? 'b'
                                                          : 'p');
            pending = brackets.back() == 'i' ? 1 : 0;
        } else if (x == "]" || x == "}") {
            if (brackets.empty()) continue;
            const char b = brackets.back();
            brackets.pop_back();
            if (b == 'b' && open.size() > 1) {
                close_scope(open.back(), out);
                open.pop_back();
            }
        } else if (x == "DEF" && k + 1 < w.size()) {
            def_in(open.back(), w[++k]);
        } else if (x == "ROUTE" && k + 3 < w.size() && w[k + 2] == "TO") {
            route_in(open.back(), node(w[k + 1]), node(w[k + 3]));
            k += 3;
        } else if (x == "IMPORT" && k + 1 < w.size()) {
            const bool as = k + 3 < w.size() && w[k + 2] == "AS";
            const std::string& n = as ? w[k + 3] : w[k + 1];
            def_in(open.back(), as ? n : n.substr(n.find('.') + 1));
            k += as ? 3 : 1;
        }
    }
    while (!open.empty()) {
        close_scope(open.back(), out);
        open.pop_back();
    }
    return out;
}

// XML: the attributes of each start tag; ProtoDeclare is a scope.
FileNames xml_names(const std::string& t) {
    FileNames out;
    std::vector<OpenScope> open(1);
    for (std::size_t i = t.find('<'); i != std::string::npos; i = t.find('<', i + 1)) {
        if (t.compare(i, 4, "<!--") == 0) {
            i = t.find("-->", i);
            if (i == std::string::npos) break;
            continue;
        }
        if (t.compare(i, 9, "<![CDATA[") == 0) {
            i = t.find("]]>", i);
            if (i == std::string::npos) break;
            continue;
        }
        const std::size_t end = t.find('>', i);
        if (end == std::string::npos) break;
        const std::string tag = t.substr(i + 1, end - i - 1);
        if (tag.starts_with("/ProtoDeclare")) {
            if (open.size() > 1) {
                close_scope(open.back(), out);
                open.pop_back();
            }
            continue;
        }
        std::map<std::string, std::string> a;
        for (std::size_t q = tag.find_first_of("'\""); q != std::string::npos;
             q = tag.find_first_of("'\"", q + 1)) {
            const std::size_t eq = tag.find_last_not_of(" \t\r\n", q - 1);
            if (eq == std::string::npos || tag[eq] != '=') continue;
            const std::size_t ne = eq == 0 ? 0 : tag.find_last_not_of(" \t\r\n", eq - 1);
            std::size_t nb = tag.find_last_of(" \t\r\n", ne);
            nb = nb == std::string::npos ? 0 : nb + 1;
            const std::size_t close = tag.find(tag[q], q + 1);
            if (close == std::string::npos) break;
            a[tag.substr(nb, ne + 1 - nb)] = tag.substr(q + 1, close - q - 1);
            q = close;
        }
        const std::string element = tag.substr(0, tag.find_first_of(" \t\r\n/"));
        if (element == "ProtoDeclare" && !tag.ends_with("/")) {
            open.emplace_back().proto = true;
        } else if (element == "ROUTE") {
            route_in(open.back(), a["fromNode"], a["toNode"]);
        } else if (element == "IMPORT") {
            def_in(open.back(), a.count("AS") ? a["AS"] : a["importedDEF"]);
        } else if (a.count("DEF")) {
            def_in(open.back(), a["DEF"]);
        }
    }
    while (!open.empty()) {
        close_scope(open.back(), out);
        open.pop_back();
    }
    return out;
}

// tovrmlx3d's warnings about ROUTEs, without the reader's prefix and positions.
std::set<std::string> tovrmlx3d_route_warnings(const fs::path& file, const fs::path& scratch) {
    const fs::path err = scratch / "tovrmlx3d.stderr";
    (void)std::system(("tovrmlx3d " + meshpost::test::quote(file) + " > /dev/null 2> " +
                       meshpost::test::quote(err))
                          .c_str());
    std::set<std::string> out;
    std::ifstream in(err);
    for (std::string line; std::getline(in, line);) {
        if (line.find("oute") == std::string::npos) continue;
        for (const char* prefix : {"Warning: ", "VRML/X3D: ", "X3D: ", "VRML: "})
            if (const std::size_t p = line.find(prefix); p != std::string::npos)
                line.erase(0, p + std::strlen(prefix));
        out.insert(line);
    }
    return out;
}

class X3dCorpusNames : public ::testing::TestWithParam<std::string> {};

TEST_P(X3dCorpusNames, OutputsHaveUniqueDefsAndRoutesNameThem) {
    const std::string rel = GetParam();
    if (rel.empty())
        GTEST_SKIP() << "no VRML/X3D files under " << x3dcorpus::kCorpusRoot
                     << " (../shared/models not installed)";
    if (x3dcorpus::is_broken(rel))
        GTEST_SKIP() << "malformed on purpose (X3dCorpus checks that it fails cleanly)";
    if (const std::string why = x3dcorpus::known_failure(rel); !why.empty())
        GTEST_SKIP() << "known failure (X3dCorpus): " << why;
    const fs::path in = x3dcorpus::kCorpusRoot / rel;
    const meshpost::test::TempDir tmp;
    const bool tovrml = have_program("tovrmlx3d");
    const auto before = tovrml ? tovrmlx3d_route_warnings(in, tmp.path) : std::set<std::string>{};
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        const std::string w = rel + " as " + to_string(f);
        const fs::path out = tmp.path / ("out" + extension(f));
        const fs::path err = tmp.path / "stderr";
        const auto r = meshpost::test::run(
            std::string(MESHPOST_CLI) + " convert " + meshpost::test::quote(in) + " -o " +
            meshpost::test::quote(out) + " 2> " + meshpost::test::quote(err));
        const std::string messages = read_file(err);
        ASSERT_EQ(r.status, 0) << w << ":\n" << messages;
        const std::string text = read_file(out);
        const FileNames names = f == Format::X3d ? xml_names(text) : classic_names(text);
        for (const ScopeNames& s : names.scopes) {
            std::set<std::string> seen;
            for (const std::string& d : s.defs)
                EXPECT_TRUE(seen.insert(d).second) << w << ": DEF " << d << " twice in a scope";
            for (const std::string& d : s.dangling)
                ADD_FAILURE() << w << ": " << d << " names a node its scope does not DEF";
        }
        std::size_t route_warnings = 0;
        for (std::size_t p = messages.find("output does not define"); p != std::string::npos;
             p = messages.find("output does not define", p + 1))
            ++route_warnings;
        EXPECT_LE(route_warnings, 1u) << w << ": one warning for the ROUTEs dropped\n" << messages;
        if (!tovrml) continue;
        for (const std::string& x : tovrmlx3d_route_warnings(out, tmp.path))
            EXPECT_TRUE(before.count(x)) << w << ": tovrmlx3d warns on the output only: " << x;
    }
    if (!tovrml) GTEST_SKIP() << "tovrmlx3d not installed (tools/setup.sh): names checked only";
}

INSTANTIATE_TEST_SUITE_P(Files, X3dCorpusNames, ::testing::ValuesIn(x3dcorpus::corpus_files()),
                         x3dcorpus::test_name);

}  // namespace
