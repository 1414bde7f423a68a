// SPDX-License-Identifier: Apache-2.0
// Relative URLs rewritten to resolve from the output's directory (issue 20).
#include "io/x3d/url_rebase.h"

#include <gtest/gtest.h>

#include <fstream>

#include "io_helpers.h"
#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

TEST(X3dUrls, RebasesExistingTargetsAndKeepsTheRestWithAWarning) {
    const meshpost::test::TempDir tmp;
    const fs::path in_dir = tmp.path / "in" / "models", out_dir = tmp.path / "out";
    fs::create_directories(in_dir / "tex");
    fs::create_directories(out_dir);
    for (const char* f : {"other.wrl", "tex/wood.png", "protos.wrl", "sky.jpg", "b.x3d"})
        std::ofstream(in_dir / f) << "x";
    const std::string wrl =
        "#VRML V2.0 utf8\n"
        "EXTERNPROTO P [ field SFFloat s ] [ \"protos.wrl#P\" \"http://example.com/p.wrl\" ]\n"
        "Inline { url \"other.wrl\" }\n"
        "Anchor { url [ \"missing.wrl#VP2\" \"#VP3\" ] children [ ] }\n"
        "Background { frontUrl \"sky.jpg\" backUrl \"/abs/sky.jpg\" }\n"
        "Script { url \"javascript: var a = 'other.wrl';\" }\n"
        "Shape { appearance Appearance { texture ImageTexture { url \"tex/wood.png\" } }\n"
        "  geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } "
        "coordIndex [ 0 1 2 -1 ] } }\n";
    const fs::path input = in_dir / "scene.wrl";
    std::ofstream(input) << wrl;
    auto r = read_scene(input);
    ASSERT_TRUE(r) << r.error().to_string();
    Diagnostics d;
    const std::size_t n = detail::rebase_urls(r->scene, input, out_dir / "scene.wrl", d);
    EXPECT_EQ(n, 4u);  // protos.wrl, other.wrl, sky.jpg, wood.png
    const auto text = encode(r->scene, Format::Vrml);
    ASSERT_TRUE(text);
    for (const char* s : {"\"../in/models/protos.wrl#P\"", "\"http://example.com/p.wrl\"",
                          "url \"../in/models/other.wrl\"", "\"missing.wrl#VP2\"", "\"#VP3\"",
                          "frontUrl \"../in/models/sky.jpg\"", "backUrl \"/abs/sky.jpg\"",
                          "'other.wrl'", "\"../in/models/tex/wood.png\""})
        EXPECT_NE(text->find(s), std::string::npos) << s << "\n" << *text;
    bool warned = false;
    for (const Diagnostic& x : d)
        warned |= x.kind == Diagnostic::Kind::Warning &&
                  x.message.find("missing.wrl#VP2") != std::string::npos;
    EXPECT_TRUE(warned);
    // The same directory: nothing changes.
    Diagnostics none;
    EXPECT_EQ(detail::rebase_urls(r->scene, input, in_dir / "again.wrl", none), 0u);
}

TEST(X3dUrls, RebasesXmlAttributesInEveryQuotingForm) {
    const meshpost::test::TempDir tmp;
    fs::create_directories(tmp.path / "a");
    fs::create_directories(tmp.path / "b");
    for (const char* f : {"i.x3d", "j.x3d", "k.png"}) std::ofstream(tmp.path / "a" / f) << "x";
    const std::string x3d =
        "<?xml version='1.0'?><X3D profile='Immersive' version='3.3'><Scene>"
        "<Inline url='\"i.x3d\" \"none.x3d\"'/><Inline url=\"&quot;j.x3d&quot;\"/>"
        "<Background frontUrl='k.png'/></Scene></X3D>";
    const fs::path input = tmp.path / "a" / "s.x3d";
    std::ofstream(input) << x3d;
    auto r = read_scene(input);
    ASSERT_TRUE(r) << r.error().to_string();
    Diagnostics d;
    EXPECT_EQ(detail::rebase_urls(r->scene, input, tmp.path / "b" / "s.x3d", d), 3u);
    const auto text = encode(r->scene, Format::X3d);
    ASSERT_TRUE(text);
    EXPECT_NE(text->find("../a/i.x3d"), std::string::npos) << *text;
    EXPECT_NE(text->find("&quot;none.x3d&quot;"), std::string::npos) << *text;
    EXPECT_NE(text->find("../a/j.x3d"), std::string::npos) << *text;
    EXPECT_NE(text->find("../a/k.png"), std::string::npos) << *text;
}

TEST(X3dUrls, OneUrl) {
    const fs::path from = "/m/in", to = "/m/out/deep";
    EXPECT_EQ(detail::rebase_url("urn:web3d:media:x", from, to), "urn:web3d:media:x");
    EXPECT_EQ(detail::rebase_url("data:image/png;base64,AA", from, to), "data:image/png;base64,AA");
    EXPECT_EQ(detail::rebase_url("#VP", from, to), "#VP");
    EXPECT_EQ(detail::rebase_url("", from, to), "");
    std::vector<std::string> missing;
    EXPECT_EQ(detail::rebase_url("gone.wrl", from, to, &missing), "gone.wrl");
    EXPECT_EQ(missing, std::vector<std::string>{"gone.wrl"});
}

}  // namespace
