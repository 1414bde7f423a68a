// SPDX-License-Identifier: Apache-2.0
// DEF names of the Normal, Color and TextureCoordinate nodes of an interpreted face set are
// written again (x3d-resources NormalInterpolatorExample.x3d: a NormalInterpolator is routed
// to a DEF'd Normal, and the ROUTE lost its target), in every encoding, after refinement
// too; a second shape with the same values USEs the node.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "io_helpers.h"
#include "meshpost/refine.h"
#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

const char* kNormalRouted =
    "#VRML V2.0 utf8\n"
    "DEF S Shape { geometry IndexedFaceSet {\n"
    "  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }\n"
    "  coordIndex [ 0 1 2 -1 0 2 3 -1 ]\n"
    "  normal DEF N Normal { vector [ 0 0 1, 0 0 1, 0 0 1, 0 0 1 ] }\n"
    "  color DEF C Color { color [ 1 0 0, 0 1 0, 0 0 1, 1 1 1 ] }\n"
    "  texCoord DEF T TextureCoordinate { point [ 0 0, 1 0, 1 1, 0 1 ] } } }\n"
    "DEF NI NormalInterpolator { key [ 0 1 ] keyValue [ 0 0 1, 0 0 1, 0 0 1, 0 0 1,\n"
    "  0 1 0, 0 1 0, 0 1 0, 0 1 0 ] }\n"
    "DEF TS TimeSensor { loop TRUE }\n"
    "ROUTE TS.fraction_changed TO NI.set_fraction\n"
    "ROUTE NI.value_changed TO N.set_vector\n";

std::size_t count(const std::string& s, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t k = s.find(what); k != std::string::npos; k = s.find(what, k + 1)) ++n;
    return n;
}

TEST(X3dChannelDefs, NormalColorAndTexCoordKeepTheirDefNamesInEveryEncoding) {
    const auto r = read_text(kNormalRouted, "normal.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
        const auto text = encode(r->scene, f);
        ASSERT_TRUE(text);
        const bool xml = f == Format::X3d;
        for (const char* n : {"N", "C", "T"}) {
            const std::string def = xml ? std::string("DEF='") + n + "'" : std::string("DEF ") + n;
            EXPECT_EQ(count(*text, def + (xml ? "" : " ")), 1u) << n << "\n" << *text;
        }
        if (have_program("tovrmlx3d")) {
            const meshpost::test::TempDir tmp;
            const fs::path file = tmp.path / ("normal." + extension(f));
            std::ofstream(file, std::ios::binary) << *text;
            EXPECT_EQ(tovrmlx3d_stderr(file), "") << *text;
        }
    }
    // Refined, the nodes keep their names (the ROUTE still has its target).
    RefineOptions options;
    options.levels = 1;
    options.uniform = true;
    const auto refined = refine(r->scene, options);
    ASSERT_TRUE(refined) << refined.error().to_string();
    ASSERT_GT(refined->scene.shapes[0].mesh.positions.size(), 4u);
    const auto text = encode(refined->scene, Format::Vrml);
    ASSERT_TRUE(text);
    EXPECT_EQ(count(*text, "DEF N Normal"), 1u) << *text;
    EXPECT_NE(text->find("ROUTE NI.value_changed TO N.set_vector"), std::string::npos) << *text;
}

TEST(X3dChannelDefs, ASecondShapeWithTheSameNormalsUsesTheNode) {
    const std::string two =
        std::string(kNormalRouted) + "Transform { translation 2 0 0 children USE S }\n";
    const auto r = read_text(two, "two.wrl");
    ASSERT_TRUE(r) << r.error().to_string();
    const auto text = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(text);
    EXPECT_EQ(count(*text, "DEF N "), 1u) << *text;
    // Either the whole Shape is USE'd, or its Normal is.
    EXPECT_TRUE(count(*text, "USE S") == 1 || count(*text, "USE N") == 1) << *text;
}

}  // namespace
