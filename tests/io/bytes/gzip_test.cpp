// SPDX-License-Identifier: Apache-2.0
// The gzip layer seen through read_scene: .wrz / .wrl.gz / .x3d.gz / .x3dv.gz.
#include <gtest/gtest.h>

#include "io/x3d/vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

Result<Decoded> read_bytes(const std::vector<std::uint8_t>& b, const std::string& name,
                           const ReadOptions& o = {}) {
    return read_scene(std::span<const std::uint8_t>(b), name, o);
}

}  // namespace

TEST(GzipVrml, ReadsGzippedVrmlAsTheSameScene) {
    const std::string text = read_file(fixture("wrl/all_fields.wrl"));
    const auto plain = read_text(text, "all_fields.wrl");
    const auto packed = read_bytes(gzip(text), "all_fields.wrz");
    ASSERT_TRUE(plain);
    ASSERT_TRUE(packed) << packed.error().to_string();
    EXPECT_EQ(packed->scene.source_format, Format::Vrml);
    expect_same_shapes(plain->scene, packed->scene, "gzip");
}

TEST(GzipVrml, ReadsGzippedX3dXmlAndClassic) {
    for (const char* f : {"x3d/all_fields.x3d", "x3d/all_fields.x3dv"}) {
        const std::string text = read_file(fixture(f));
        const auto plain = read_text(text, fs::path(f).filename().string());
        const auto packed = read_bytes(gzip(text), fs::path(f).filename().string() + ".gz");
        ASSERT_TRUE(packed) << packed.error().to_string();
        expect_same_shapes(plain->scene, packed->scene, f);
    }
}

TEST(GzipVrml, SniffsGzipRatherThanTrustingTheExtension) {
    const std::string text = read_file(fixture("wrl/tetra.wrl"));
    const auto packed = read_bytes(gzip(text), "tetra.wrl");  // gzip named .wrl
    ASSERT_TRUE(packed) << packed.error().to_string();
    const auto plain = read_text(text, "tetra.wrz");  // text named .wrz
    ASSERT_TRUE(plain) << plain.error().to_string();
    expect_same_shapes(plain->scene, packed->scene, "sniff");
}

TEST(GzipVrml, RejectsTruncatedStream) {
    auto b = gzip(read_file(fixture("wrl/all_fields.wrl")));
    b.resize(b.size() / 2);
    const auto r = read_bytes(b, "cut.wrz");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
    EXPECT_TRUE(r.error().where.has_byte_offset);
    EXPECT_EQ(r.error().where.file, "cut.wrz");
}

TEST(GzipVrml, RejectsTruncatedTrailer) {
    auto b = gzip(read_file(fixture("wrl/tetra.wrl")));
    b.resize(b.size() - 4);  // ISIZE missing
    const auto r = read_bytes(b, "trailer.wrz");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
}

TEST(GzipVrml, RejectsBombOverTheInflateLimit) {
    std::string text = "#VRML V2.0 utf8\n";
    text += std::string(4 << 20, ' ');
    ReadOptions o;
    o.limits.max_inflated_bytes = 1 << 20;
    const auto r = read_bytes(gzip(text), "bomb.wrz", o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded);
}

TEST(GzipVrml, AcceptsConcatenatedMembers) {
    const std::string text = read_file(fixture("wrl/tetra.wrl"));
    const std::size_t half = text.size() / 2;
    auto a = gzip(text.substr(0, half));
    const auto b = gzip(text.substr(half));
    a.insert(a.end(), b.begin(), b.end());
    const auto r = read_bytes(a, "two.wrz");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.face_count(), 4u);
}

TEST(GzipVrml, RejectsTrailingGarbage) {
    auto a = gzip(read_file(fixture("wrl/tetra.wrl")));
    a.push_back('x');
    a.push_back('y');
    const auto r = read_bytes(a, "garbage.wrz");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
}

TEST(GzipVrml, RejectsGzipInsideGzip) {
    const auto inner = gzip(read_file(fixture("wrl/tetra.wrl")));
    const auto outer =
        gzip(std::string_view(reinterpret_cast<const char*>(inner.data()), inner.size()));
    const auto r = read_bytes(outer, "double.wrz");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
}

TEST(GzipVrml, ReadsTheSharedGzippedX3d) {
    const fs::path p =
        fs::path(MESHPOST_SHARED_MODELS_DIR) / "castle-engine-demo-models/x3d/axis.x3d.gz";
    if (!fs::exists(p)) GTEST_SKIP() << p << " absent";
    const auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.size(), 6u);
}
