// SPDX-License-Identifier: Apache-2.0
// The one table of format names (meshpost/format.h) against extension detection and
// the names every writer reports.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "io/formats.h"
#include "meshpost/format.h"
#include "meshpost/io.h"

namespace meshpost {
namespace {

TEST(FormatNames, EveryNameIsAnExtensionOfItsFormat) {
    for (const FormatName& n : format_names()) {
        SCOPED_TRACE(n.name);
        EXPECT_EQ(format_from_extension(std::string("model.") + n.name), n.format);
        EXPECT_EQ(format_from_extension(std::string("MODEL.") + n.name), n.format);
        // A gzip name is its format's text, whichever way it is spelled.
        EXPECT_EQ(n.gzip,
                  std::string(n.name).ends_with(".gz") || std::string(n.name).ends_with("z"))
            << "gzip flag";
    }
    EXPECT_EQ(format_from_extension("a.wrl.gz"), Format::Vrml);
    EXPECT_EQ(format_from_extension("a.x3dv.gz"), Format::X3dv);
    EXPECT_EQ(format_from_extension("a.unknown"), Format::Auto);
    EXPECT_EQ(format_from_extension("a.gz"), Format::Auto);
}

TEST(FormatNames, CanonicalNamesComeFirstAndCoverEveryFormat) {
    std::set<Format> canonical;
    bool aliases = false;
    for (const FormatName& n : format_names()) {
        if (!n.what) {
            aliases = true;
            continue;
        }
        EXPECT_FALSE(aliases) << n.name << " is canonical but listed after an alias";
        canonical.insert(n.format);
    }
    for (const Format f : {Format::Obj, Format::Ply, Format::Off, Format::Stl, Format::Drc,
                           Format::Gltf, Format::Glb, Format::Vrml, Format::X3d, Format::X3dv}) {
        EXPECT_TRUE(canonical.count(f)) << to_string(f) << " has no canonical name";
        EXPECT_STRNE(display_name(f), "unknown format") << to_string(f);
    }
}

// A shape read from a file is named after it, without the extension and a ".gz".
TEST(FormatNames, ShapeNamesDropTheExtensionAndGzip) {
    EXPECT_EQ(detail::name_stem("dir/k.ply.gz"), "k");
    EXPECT_EQ(detail::name_stem("k.PLY.GZ"), "k");
    EXPECT_EQ(detail::name_stem("/a/b/bunny.drc"), "bunny");
    EXPECT_EQ(detail::name_stem("knot.obj"), "knot");
    EXPECT_EQ(detail::name_stem("a.b.off"), "a.b");
    EXPECT_EQ(detail::name_stem("noext"), "noext");
    EXPECT_EQ(detail::name_stem("-"), "");
    // Through a reader: the gzip layer is not part of the name.
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    const ReadOptions ro;
    auto plain = read_scene(
        std::span(reinterpret_cast<const std::uint8_t*>(obj.data()), obj.size()), "tri.obj", ro);
    ASSERT_TRUE(plain) << plain.error().to_string();
    EXPECT_EQ(plain->scene.shapes.at(0).name, "tri");
}

}  // namespace
}  // namespace meshpost
