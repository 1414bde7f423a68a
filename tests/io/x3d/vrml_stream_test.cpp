// SPDX-License-Identifier: Apache-2.0
// The streaming VRML97 / X3D classic reader: shapes handed on before the end of
// the input, streamed == in memory for any window and chunk size, gzip, stdin and
// pipes, error locations mid-stream, and memory bounded by the window.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <thread>

#include "io/bytes/byte_source.h"
#include "io/x3d/vrml_parser.h"
#include "vrml_test_helpers.h"

using namespace meshpost;
using namespace vrmltest;

namespace {

// Header, one small Shape, then `comment_bytes` of comment lines, made on the fly:
// the test never holds the whole input.
class CommentFloodSource final : public detail::ByteSource {
public:
    explicit CommentFloodSource(std::uint64_t comment_bytes) : left_(comment_bytes) {}
    Result<std::size_t> read(std::span<char> dst) override {
        std::size_t n = 0;
        while (n < dst.size()) {
            if (head_pos_ < kHead.size()) {
                dst[n++] = kHead[head_pos_++];
            } else if (left_ > 0) {
                dst[n++] = (left_ % 80 == 0) ? '\n' : (left_ % 80 == 79 ? '#' : 'x');
                --left_;
            } else {
                break;
            }
        }
        served_ += n;
        return n;
    }
    std::uint64_t served() const { return served_; }

private:
    static constexpr std::string_view kHead =
        "#VRML V2.0 utf8\n"
        "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } "
        "coordIndex [0 1 2 -1] } }\n#";
    std::size_t head_pos_ = 0;
    std::uint64_t left_, served_ = 0;
};

// A grid of `n` x `n` quads as an IndexedFaceSet (coord before coordIndex, as
// our writer and most exporters write it).
std::string grid_shape(const std::string& def, int n, float dx) {
    std::string s = "DEF " + def +
                    " Shape {\n  appearance Appearance { material Material { diffuseColor 1 0.5 "
                    "0 } }\n  geometry IndexedFaceSet {\n    coord Coordinate { point [\n";
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            s += "      " + std::to_string(dx + float(i) / n) + " " + std::to_string(float(j) / n) +
                 " " + std::to_string(0.01f * float((i * j) % 7)) + ",\n";
    s += "    ] }\n    coordIndex [\n";
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int a = j * (n + 1) + i;
            s += "      " + std::to_string(a) + " " + std::to_string(a + 1) + " " +
                 std::to_string(a + n + 2) + " " + std::to_string(a + n + 1) + " -1\n";
        }
    s += "    ]\n  }\n}\n";
    return s;
}

// Every construct that keeps source text or state across tokens: WorldInfo title,
// PROTO and instances, ROUTE, Switch extra fields, DEF/USE of shapes and groups,
// a Shape passed through, strings with '#', ',' and escapes, comments.
std::string scene_text(int shapes, int n) {
    std::string s = "#VRML V2.0 utf8\n# a streamed scene\n";
    s += "WorldInfo { title \"Stream \\\"test\\\" # not a comment, really\" info [ \"a\" ] }\n";
    s += "PROTO Thing [ field SFVec3f size 1 1 1 ] { Box { size IS size } }\n";
    s += "DEF VP Viewpoint { position 0 0 10 description \"view, one\" }\n";
    s += "DEF TS TimeSensor { loop TRUE }\n";
    for (int k = 0; k < shapes; ++k) {
        s += "DEF T" + std::to_string(k) + " Transform { translation " + std::to_string(k) +
             " 0 0 children [\n";
        s += grid_shape("S" + std::to_string(k), n, float(k));
        s += "] }\n# between shapes " + std::to_string(k) + "\n";
    }
    s += "DEF SW Switch { whichChoice 0 choice [ USE S0 Shape { geometry Box { } } ] }\n";
    s += "USE T1\nUSE VP\nThing { size 2 2 2 }\n";
    s += "ROUTE TS.fraction_changed TO VP.set_bind\n";
    return s;
}

void expect_same_scene(const Scene& a, const Scene& b, const std::string& what) {
    expect_same_shapes(a, b, what);
    ASSERT_EQ(a.nodes.size(), b.nodes.size()) << what;
    for (std::size_t i = 0; i < a.nodes.size(); ++i) {
        const Node& x = a.nodes[i];
        const Node& y = b.nodes[i];
        const std::string w = what + " node " + std::to_string(i);
        EXPECT_EQ(x.kind, y.kind) << w;
        EXPECT_EQ(x.name, y.name) << w;
        EXPECT_EQ(x.type, y.type) << w;
        EXPECT_EQ(text_of(x.verbatim), text_of(y.verbatim)) << w;
        EXPECT_EQ(syntax_of(x.verbatim), syntax_of(y.verbatim)) << w;
        EXPECT_EQ(text_of(x.extra_fields), text_of(y.extra_fields)) << w;
        EXPECT_EQ(syntax_of(x.extra_fields), syntax_of(y.extra_fields)) << w;
        EXPECT_EQ(x.children, y.children) << w;
        EXPECT_EQ(x.shapes, y.shapes) << w;
        EXPECT_EQ(x.transform.translation, y.transform.translation) << w;
    }
    EXPECT_EQ(a.roots, b.roots) << what;
    EXPECT_EQ(a.materials.size(), b.materials.size()) << what;
    EXPECT_EQ(a.textures.size(), b.textures.size()) << what;
    EXPECT_EQ(a.header_comment, b.header_comment) << what;
}

struct Parsed {
    Result<Scene> scene = make_error(ErrorCode::Internal, "not run");
    Diagnostics diagnostics;
    detail::VrmlStreamStats stats;
    std::vector<std::uint64_t> served_at_shape;  // source bytes served at each on_shape
};

Parsed parse_memory(std::string_view text, const ReadOptions& o = {}) {
    Parsed p;
    const detail::ReadContext ctx{"s.wrl", {}, &o, &p.diagnostics};
    p.scene = detail::parse_vrml(text, Format::Vrml, ctx);
    return p;
}

Parsed parse_chunked(std::string_view text, std::size_t window, std::size_t chunk,
                     bool reopenable = true, ReadOptions o = {}) {
    Parsed p;
    ChunkedSource source(text, chunk, reopenable);
    auto user = o.on_shape;
    o.on_shape = [&](const Scene& s, std::uint32_t i) -> Status {
        p.served_at_shape.push_back(source.served());
        return user ? user(s, i) : Status(Ok{});
    };
    const detail::ReadContext ctx{"s.wrl", {}, &o, &p.diagnostics};
    p.scene = detail::parse_vrml_stream(source, Format::Vrml, ctx, window, &p.stats);
    return p;
}

void expect_same_outcome(const Parsed& a, const Parsed& b, const std::string& what) {
    ASSERT_EQ(bool(a.scene), bool(b.scene))
        << what << ": " << (a.scene ? b.scene.error().to_string() : a.scene.error().to_string());
    if (a.scene) {
        expect_same_scene(*a.scene, *b.scene, what);
    } else {
        EXPECT_EQ(a.scene.error().code, b.scene.error().code) << what;
        EXPECT_EQ(a.scene.error().message, b.scene.error().message) << what;
        EXPECT_EQ(a.scene.error().where.to_string(), b.scene.error().where.to_string()) << what;
        EXPECT_EQ(a.scene.error().where.byte_offset, b.scene.error().where.byte_offset) << what;
    }
    ASSERT_EQ(a.diagnostics.size(), b.diagnostics.size()) << what;
    for (std::size_t i = 0; i < a.diagnostics.size(); ++i)
        EXPECT_EQ(a.diagnostics[i].to_string(), b.diagnostics[i].to_string()) << what;
}

fs::path temp_file(const std::string& name, std::string_view bytes) {
    const fs::path p =
        fs::temp_directory_path() / ("meshpost_stream_" + std::to_string(::getpid()) + "_" + name);
    std::FILE* f = std::fopen(p.c_str(), "wb");
    EXPECT_NE(f, nullptr);
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
    return p;
}

std::string_view as_text(const std::vector<std::uint8_t>& b) {
    return {reinterpret_cast<const char*>(b.data()), b.size()};
}

}  // namespace

TEST(VrmlStream, HandsOnEachShapeBeforeTheRestOfTheFileIsRead) {
    const std::string text = scene_text(12, 40);
    ASSERT_GT(text.size(), 12u * 64 * 1024 / 2);
    const auto p = parse_chunked(text, 4096, 4096);
    ASSERT_TRUE(p.scene) << p.scene.error().to_string();
    ASSERT_EQ(p.served_at_shape.size(), 12u);  // S0..S11; the Box Shape is passed through
    for (std::size_t k = 0; k < 12; ++k) {
        // Shape k ends before the text of T(k+1) begins; at most a window further on.
        const std::size_t next = text.find("DEF T" + std::to_string(k + 1) + " Transform");
        const std::size_t bound = (next == std::string::npos ? text.find("DEF SW") : next) + 8192;
        EXPECT_LT(p.served_at_shape[k], bound) << "shape " << k;
    }
    EXPECT_LT(p.served_at_shape[0], text.size() / 8);
    EXPECT_EQ(p.stats.bytes_read, text.size());
}

TEST(VrmlStream, ReadSceneFromAPipeDeliversShapesBeforeTheWriterFinishes) {
    // The writer sends half the file, then waits until the reader has handed on a
    // shape; a reader that slurped the whole input first would never do that.
    const std::string text = scene_text(6, 30);
    const std::size_t half = text.find("DEF T4 Transform");
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    std::atomic<bool> got_shape{false};
    std::atomic<bool> waited_out{false};
    std::thread writer([&] {
        auto put = [&](std::string_view s) {
            while (!s.empty()) {
                const ssize_t n = ::write(fds[1], s.data(), s.size());
                if (n <= 0) return;
                s.remove_prefix(static_cast<std::size_t>(n));
            }
        };
        put(std::string_view(text).substr(0, half));
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (!got_shape && std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        waited_out = !got_shape;
        put(std::string_view(text).substr(half));
        ::close(fds[1]);
    });
    ReadOptions o;
    std::vector<std::size_t> faces;
    o.on_shape = [&](const Scene& s, std::uint32_t i) -> Status {
        faces.push_back(s.shapes[i].mesh.face_count());
        got_shape = true;
        return Ok{};
    };
    const auto r = read_scene_fd(fds[0], "pipe.wrl", o);
    writer.join();
    ::close(fds[0]);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_FALSE(waited_out) << "no shape was handed on while the input was still open";
    EXPECT_EQ(faces.size(), 6u);
    EXPECT_EQ(faces[0], 30u * 30 * 2);
    const auto mem = read_text(text, "pipe.wrl");
    ASSERT_TRUE(mem);
    expect_same_scene(mem->scene, r->scene, "pipe");
}

TEST(VrmlStream, LargeFileParsesIdenticallyStreamedAndFromMemory) {
    const std::string text = scene_text(24, 60);
    ASSERT_GT(text.size(), 4u << 20);  // several MiB: many windows
    const auto mem = parse_memory(text);
    ASSERT_TRUE(mem.scene) << mem.scene.error().to_string();
    for (const std::size_t chunk : {std::size_t{65536}, std::size_t{4093}}) {
        const auto s = parse_chunked(text, detail::kDefaultWindowBytes, chunk);
        expect_same_outcome(mem, s, "chunk " + std::to_string(chunk));
        EXPECT_LE(s.stats.max_window_bytes, detail::kDefaultWindowBytes);
    }
    // And through read_scene on a file, as the CLI reads it.
    const fs::path f = temp_file("large.wrl", text);
    const auto r = read_scene(f);
    fs::remove(f);
    ASSERT_TRUE(r) << r.error().to_string();
    expect_same_scene(*mem.scene, r->scene, "file");
}

TEST(VrmlStream, TokensSpanningChunkBoundariesWithATinyWindow) {
    const std::string text = scene_text(3, 4);
    const auto mem = parse_memory(text);
    ASSERT_TRUE(mem.scene) << mem.scene.error().to_string();
    for (const std::size_t window : {std::size_t{1}, std::size_t{7}, std::size_t{16}})
        for (const std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{7}}) {
            const auto s = parse_chunked(text, window, chunk);
            expect_same_outcome(
                mem, s, "window " + std::to_string(window) + " chunk " + std::to_string(chunk));
        }
}

TEST(VrmlStream, EveryFixtureGivesTheSameResultOrErrorWithATinyWindow) {
    std::size_t files = 0;
    for (const char* dir : {"wrl", "x3d", "bad"}) {
        const fs::path d = fixture(dir);
        if (!fs::exists(d)) continue;
        for (const auto& e : fs::recursive_directory_iterator(d)) {
            const std::string ext = e.path().extension().string();
            if (ext != ".wrl" && ext != ".x3dv") continue;
            const std::string text = read_file(e.path());
            if (text.starts_with("\x1f\x8b")) continue;
            ++files;
            const auto mem = parse_memory(text);
            for (const std::size_t chunk : {std::size_t{1}, std::size_t{5}, std::size_t{64}}) {
                const auto s = parse_chunked(text, 7, chunk);
                expect_same_outcome(
                    mem, s, e.path().filename().string() + " chunk " + std::to_string(chunk));
            }
        }
    }
    EXPECT_GT(files, 10u);
}

TEST(VrmlStream, ReadsGzipAsAStream) {
    const std::string text = scene_text(10, 50);
    const auto packed = gzip(text);
    const fs::path f = temp_file("scene.wrz", as_text(packed));
    const auto r = read_scene(f);
    ASSERT_TRUE(r) << r.error().to_string();
    const auto mem = parse_memory(text);
    ASSERT_TRUE(mem.scene);
    expect_same_scene(*mem.scene, r->scene, "gzip file");
    // Errors inside an index field are located by inflating the file again.
    std::string bad = text;
    const std::size_t at = bad.rfind(" -1\n    ]");
    bad.replace(at, 3, " 99999");
    const auto bad_packed = gzip(bad);
    const fs::path g = temp_file("bad.wrz", as_text(bad_packed));
    const auto e = read_scene(g);
    const auto e_mem = read_text(bad, "bad.wrz");
    ASSERT_FALSE(e);
    ASSERT_FALSE(e_mem);
    EXPECT_EQ(e.error().where.line, e_mem.error().where.line);
    EXPECT_EQ(e.error().where.column, e_mem.error().where.column);
    EXPECT_GT(e.error().where.line, 100u);
    fs::remove(f);
    fs::remove(g);
}

TEST(VrmlStream, GzipThroughTinyReadsIsTheSameAsInflatingWhole) {
    const std::string text = scene_text(2, 8);
    const auto packed = gzip(text);
    // Two members, read one byte at a time: magic bytes split across reads too.
    std::vector<std::uint8_t> two = gzip(std::string_view(text).substr(0, 1000));
    const auto rest = gzip(std::string_view(text).substr(1000));
    two.insert(two.end(), rest.begin(), rest.end());
    using Bytes = std::vector<std::uint8_t>;
    for (const Bytes* bytes : {&packed, static_cast<const Bytes*>(&two)}) {
        auto raw = std::make_unique<ChunkedSource>(as_text(*bytes), 1);
        auto gz = detail::gzip_source(std::move(raw), 1ull << 30, "x.wrz");
        const auto got = detail::read_all(*gz, 1ull << 30, "x.wrz");
        ASSERT_TRUE(got) << got.error().to_string();
        EXPECT_EQ(*got, text);
    }
}

TEST(VrmlStream, RejectsTruncatedAndOverLimitGzipFilesWhileStreaming) {
    const std::string text = scene_text(4, 40);
    auto packed = gzip(text);
    packed.resize(packed.size() / 2);
    const fs::path f = temp_file("cut.wrz", as_text(packed));
    const auto r = read_scene(f);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
    EXPECT_TRUE(r.error().where.has_byte_offset);
    EXPECT_LE(r.error().where.byte_offset, packed.size());
    EXPECT_GT(r.error().where.byte_offset, 0u);
    EXPECT_EQ(r.error().where.file, f.string());
    // The bomb: the cap is hit as bytes are produced, not after inflating all.
    const std::string bomb_text = "#VRML V2.0 utf8\n" + std::string(8 << 20, ' ');
    const fs::path b = temp_file("bomb.wrz", as_text(gzip(bomb_text)));
    ReadOptions o;
    o.limits.max_inflated_bytes = 1 << 20;
    const auto rb = read_scene(b, o);
    ASSERT_FALSE(rb);
    EXPECT_EQ(rb.error().code, ErrorCode::LimitExceeded);
    // Trailing garbage after the member.
    auto garbage = gzip(scene_text(1, 2));
    garbage.push_back('x');
    garbage.push_back('y');
    const fs::path t = temp_file("garbage.wrz", as_text(garbage));
    const auto rt = read_scene(t);
    ASSERT_FALSE(rt);
    EXPECT_EQ(rt.error().code, ErrorCode::Parse);
    EXPECT_TRUE(rt.error().where.has_byte_offset);
    fs::remove(f);
    fs::remove(b);
    fs::remove(t);
}

TEST(VrmlStream, ReadsStandardInputGivenAsDash) {
    const std::string text = scene_text(3, 10);
    const fs::path f = temp_file("stdin.wrl", text);
    const int saved = ::dup(0);
    const int in = ::open(f.c_str(), O_RDONLY);
    ASSERT_GE(in, 0);
    ASSERT_EQ(::dup2(in, 0), 0);
    ::close(in);
    std::size_t shapes = 0;
    ReadOptions o;
    o.on_shape = [&](const Scene&, std::uint32_t) -> Status {
        ++shapes;
        return Ok{};
    };
    const auto r = read_scene("-", o);
    ::dup2(saved, 0);
    ::close(saved);
    fs::remove(f);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(shapes, 3u);
    EXPECT_EQ(r->scene.source_format, Format::Vrml);
    const auto mem = read_text(text, "-");
    ASSERT_TRUE(mem);
    expect_same_scene(mem->scene, r->scene, "stdin");
}

TEST(VrmlStream, ErrorsDeepInTheStreamKeepLineColumnAndByteOffset) {
    const std::string good = scene_text(8, 40);
    // A lexical error (a NUL byte) far past the first windows.
    std::string nul = good;
    const std::size_t at = nul.find("DEF T6 Transform");
    nul[at + 4] = '\0';
    std::uint32_t line = 1, column = 1;
    for (std::size_t i = 0; i < at + 4; ++i) {
        if (nul[i] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
    const auto s = parse_chunked(nul, 4096, 1000);
    ASSERT_FALSE(s.scene);
    EXPECT_EQ(s.scene.error().where.line, line);
    EXPECT_EQ(s.scene.error().where.column, column);
    EXPECT_TRUE(s.scene.error().where.has_byte_offset);
    EXPECT_EQ(s.scene.error().where.byte_offset, at + 4);
    expect_same_outcome(parse_memory(nul), s, "nul");
    // A semantic error located by re-reading: coordIndex value past the points.
    std::string range = good;
    const std::size_t in_t5 = range.find("coordIndex", range.find("DEF S5 Shape"));
    const std::size_t value = range.find(" -1", in_t5 + 200);
    range.replace(value, 3, " 77777");
    const auto mem = parse_memory(range);
    const auto str = parse_chunked(range, 4096, 512);
    ASSERT_FALSE(mem.scene);
    expect_same_outcome(mem, str, "index range");
    EXPECT_GT(str.scene.error().where.line, 1000u);
    // A source that cannot be reopened (stdin) locates it at the field's start.
    const auto once = parse_chunked(range, 4096, 512, false);
    ASSERT_FALSE(once.scene);
    EXPECT_EQ(once.scene.error().code, mem.scene.error().code);
    const std::size_t bracket = range.find('[', in_t5);
    EXPECT_EQ(once.scene.error().where.byte_offset, bracket);
    EXPECT_LT(once.scene.error().where.line, mem.scene.error().where.line);
}

TEST(VrmlStream, FiftyMegabytesOfCommentsNeedOnlyTheWindow) {
    CommentFloodSource source(50ull << 20);
    const ReadOptions o;
    Diagnostics d;
    const detail::ReadContext ctx{"flood.wrl", {}, &o, &d};
    detail::VrmlStreamStats stats;
    const auto r = detail::parse_vrml_stream(source, Format::Vrml, ctx, 4096, &stats);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->shapes.size(), 1u);
    EXPECT_GT(source.served(), 50ull << 20);
    EXPECT_EQ(stats.bytes_read, source.served());
    EXPECT_LE(stats.max_window_bytes, 4096u);
    EXPECT_LT(stats.max_captured_bytes, 100u);  // the Shape's text up to its coord
}

TEST(VrmlStream, RefinedShapesDoNotKeepTheirTextButPassthroughDoes) {
    // One big refinable shape: its text is released once the coord is read.
    const std::string big = "#VRML V2.0 utf8\n" + grid_shape("G", 200, 0);
    const auto s = parse_chunked(big, 4096, 4096);
    ASSERT_TRUE(s.scene) << s.scene.error().to_string();
    EXPECT_GT(big.size(), 2u << 20);
    EXPECT_LE(s.stats.max_window_bytes, 4096u);
    EXPECT_LT(s.stats.max_captured_bytes, 4096u);
    // A 3 MB passthrough node is the scene's own content: kept whole, window small.
    std::string pass = "#VRML V2.0 utf8\nDEF P PositionInterpolator { key [";
    for (int i = 0; i < 300000; ++i) pass += " 0." + std::to_string(i);
    pass += " ] }\n";
    const auto p = parse_chunked(pass, 4096, 4096);
    ASSERT_TRUE(p.scene) << p.scene.error().to_string();
    ASSERT_EQ(p.scene->nodes.size(), 1u);
    EXPECT_EQ(text_of(p.scene->nodes[0].verbatim).size(), pass.size() - 17);
    EXPECT_LE(p.stats.max_window_bytes, 4096u);
    EXPECT_EQ(text_of(parse_memory(pass).scene->nodes[0].verbatim),
              text_of(p.scene->nodes[0].verbatim));
}

TEST(VrmlStream, SharedShapesAreHandedOnOnceAndStayShared) {
    const std::string text =
        "#VRML V2.0 utf8\n"
        "DEF G Transform { children [ DEF S Shape { geometry IndexedFaceSet {"
        " coord Coordinate { point [0 0 0, 1 0 0, 0 1 0, 1 1 0] } coordIndex [0 1 2 -1 1 3 2] } }"
        " ] }\n"
        "USE S\nTransform { translation 1 0 0 children [ USE G USE S ] }\n"
        "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 0 1] }"
        " coordIndex [0 1 2] } }\n";
    std::vector<std::pair<std::uint32_t, std::size_t>> seen;
    ReadOptions o;
    o.keep_shape_meshes = false;
    o.on_shape = [&](const Scene& s, std::uint32_t i) -> Status {
        EXPECT_EQ(s.shapes.size(), i + 1u);  // complete, and the latest one
        seen.emplace_back(i, s.shapes[i].mesh.face_count());
        return Ok{};
    };
    const auto r = read_text(text, "shared.wrl", o);
    ASSERT_TRUE(r) << r.error().to_string();
    ASSERT_EQ(seen.size(), 2u);
    EXPECT_EQ(seen[0], std::make_pair(0u, std::size_t{2}));
    EXPECT_EQ(seen[1], std::make_pair(1u, std::size_t{1}));
    ASSERT_EQ(r->scene.shapes.size(), 2u);
    EXPECT_EQ(r->scene.shapes[0].mesh.face_count(), 0u);  // released after the callback
    std::size_t refs_to_s = 0;
    for (const Node& n : r->scene.nodes)
        for (const std::uint32_t sh : n.shapes) refs_to_s += sh == 0;
    EXPECT_EQ(refs_to_s, 3u);  // DEF S, USE S, USE S (USE G shares G's node)
    std::uint32_t g = 0;
    while (g < r->scene.nodes.size() && r->scene.nodes[g].name != "G") ++g;
    ASSERT_LT(g, r->scene.nodes.size());
    std::size_t parents_of_g = std::count(r->scene.roots.begin(), r->scene.roots.end(), g);
    for (const Node& n : r->scene.nodes)
        parents_of_g += std::count(n.children.begin(), n.children.end(), g);
    EXPECT_EQ(parents_of_g, 2u);  // one node under two parents, not a copy
}

TEST(VrmlStream, AnErrorFromTheCallbackStopsTheRead) {
    const std::string text = scene_text(5, 4);
    int calls = 0;
    ReadOptions o;
    o.on_shape = [&](const Scene&, std::uint32_t i) -> Status {
        ++calls;
        if (i == 1) return make_error(ErrorCode::Usage, "enough");
        return Ok{};
    };
    const auto r = read_text(text, "stop.wrl", o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "enough");
    EXPECT_EQ(calls, 2);
}

TEST(VrmlStream, OtherFormatsHandShapesOnAfterDecoding) {
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::size_t faces = 0;
    ReadOptions o;
    o.on_shape = [&](const Scene& s, std::uint32_t i) -> Status {
        faces += s.shapes[i].mesh.face_count();
        return Ok{};
    };
    const auto r = read_text(obj, "t.obj", o);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(faces, 1u);
}

TEST(VrmlStream, RefusesAShapeWhoseMeshGeometryIsReplacedByAnUnsupportedOne) {
    // The text of a Shape is released once its IndexedFaceSet has coordinates; a
    // second geometry field that then makes it a passthrough Shape is refused.
    const std::string text =
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 "
        "0 0, 0 1 0] } coordIndex [0 1 2] } geometry Box { } }\n";
    const auto r = read_text(text, "twice.wrl");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
    EXPECT_EQ(r.error().where.line, 2u);
}

TEST(VrmlStream, SharedModelsReadTheSameFromAFileAsFromMemory) {
    const fs::path root(MESHPOST_SHARED_MODELS_DIR);
    if (!fs::exists(root)) GTEST_SKIP() << root << " absent";
    std::size_t files = 0;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
        if (!e.is_regular_file()) continue;
        const Format f = format_from_extension(e.path().string());
        if (f != Format::Vrml && f != Format::X3dv) continue;
        ++files;
        const std::string bytes = read_file(e.path());
        const auto streamed = read_scene(e.path());
        const auto mem = read_text(bytes, e.path().string());
        const std::string what = e.path().filename().string();
        ASSERT_EQ(bool(streamed), bool(mem)) << what;
        if (!mem) {
            EXPECT_EQ(streamed.error().code, mem.error().code) << what;
            EXPECT_EQ(streamed.error().where.to_string(), mem.error().where.to_string()) << what;
            continue;
        }
        expect_same_scene(mem->scene, streamed->scene, what);
        if (!bytes.starts_with("\x1f\x8b")) {
            const auto tiny = parse_chunked(bytes, 7, 5);
            ASSERT_TRUE(tiny.scene) << what << ": " << tiny.scene.error().to_string();
            expect_same_scene(mem->scene, *tiny.scene, what + " (7-byte window)");
        }
    }
    EXPECT_GT(files, 0u);
}
