// SPDX-License-Identifier: Apache-2.0
// The one table of format names (meshpost/format.h) against extension detection and
// the names every writer reports.
#include <gtest/gtest.h>

#include <set>
#include <string>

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

}  // namespace
}  // namespace meshpost
