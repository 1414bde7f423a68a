// SPDX-License-Identifier: Apache-2.0
// The VRML/X3D writer's DEF names: unique in every file it writes (DEF is an XML ID in
// X3D; a VRML reader warns of a name defined again), the input's names kept where they
// were unique, and its USEs and ROUTEs pointing at the node they meant.
#include <unistd.h>

#include <cctype>
#include <map>
#include <set>

#include "io/x3d/vrml_test_helpers.h"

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
