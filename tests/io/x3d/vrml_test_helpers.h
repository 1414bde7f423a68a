// SPDX-License-Identifier: Apache-2.0
// Helpers shared by the VRML/X3D suites (vrml_test.cpp, x3d_test.cpp, grammar_test.cpp,
// vrml_stream_test.cpp, ...), gzip_test.cpp and cross_format_test.cpp.
#pragma once

#include <gtest/gtest.h>
#include <pthread.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "io/bytes/byte_source.h"
#include "meshpost/io.h"

namespace vrmltest {

namespace fs = std::filesystem;
using namespace meshpost;

// Serves a string in chunks of at most `chunk` bytes and counts what it served;
// never offers the whole buffer, so the tokenizer must use its window.
class ChunkedSource final : public detail::ByteSource {
public:
    ChunkedSource(std::string_view text, std::size_t chunk, bool reopenable = true)
        : text_(text), chunk_(chunk), reopenable_(reopenable) {}
    Result<std::size_t> read(std::span<char> dst) override {
        const std::size_t n = std::min({dst.size(), chunk_, text_.size() - pos_});
        std::memcpy(dst.data(), text_.data() + pos_, n);
        pos_ += n;
        return n;
    }
    std::unique_ptr<detail::ByteSource> reopen() const override {
        if (!reopenable_) return nullptr;
        return std::make_unique<ChunkedSource>(text_, chunk_, true);
    }
    std::size_t served() const { return pos_; }

private:
    std::string_view text_;
    std::size_t chunk_, pos_ = 0;
    bool reopenable_;
};

/// The text of a node's verbatim source or extra fields ("" when there is none).
inline std::string text_of(const std::optional<Verbatim>& v) { return v ? v->text : std::string(); }
/// Its syntax (Format::Auto when there is none).
inline Format syntax_of(const std::optional<Verbatim>& v) { return v ? v->syntax : Format::Auto; }

inline std::vector<std::uint8_t> bytes_of(std::string_view s) {
    return {reinterpret_cast<const std::uint8_t*>(s.data()),
            reinterpret_cast<const std::uint8_t*>(s.data()) + s.size()};
}

/// `text` as one gzip member (zlib, level 9).
inline std::vector<std::uint8_t> gzip(std::string_view text) {
    z_stream zs{};
    EXPECT_EQ(deflateInit2(&zs, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
    std::vector<std::uint8_t> out(deflateBound(&zs, static_cast<uLong>(text.size())) + 64);
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
    zs.avail_in = static_cast<uInt>(text.size());
    zs.next_out = out.data();
    zs.avail_out = static_cast<uInt>(out.size());
    EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
    out.resize(zs.total_out);
    deflateEnd(&zs);
    return out;
}

inline std::string read_file(const fs::path& p) {
    const std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline fs::path fixture(const std::string& rel) { return fs::path(MESHPOST_FIXTURES_DIR) / rel; }

/// Reads text through read_scene (gzip layer and sniffing included).
inline Result<Decoded> read_text(std::string_view text, const std::string& name,
                                 const ReadOptions& options = {}) {
    const auto b = bytes_of(text);
    return read_scene(std::span<const std::uint8_t>(b), name, options);
}

/// `text` read as `name`; if it does not parse, a test failure naming the reader's
/// error and an empty scene (the caller's own expectations then fail).
inline Decoded parsed(std::string_view text, const std::string& name) {
    auto r = read_text(text, name);
    EXPECT_TRUE(r) << r.error().to_string();
    return r ? std::move(r).value() : Decoded{};
}

/// Reads a fixture by bytes, named by its file name (so messages say "x.wrl:l:c").
inline Result<Decoded> read_fixture(const std::string& rel, const ReadOptions& options = {}) {
    const std::string text = read_file(fixture(rel));
    return read_text(text, fs::path(rel).filename().string(), options);
}

/// `r` is an error with this code at this line and column.
inline void expect_error_at(const Result<Decoded>& r, ErrorCode code, std::uint32_t line,
                            std::uint32_t column) {
    ASSERT_FALSE(r.has_value()) << "expected an error";
    EXPECT_EQ(r.error().code, code) << r.error().to_string();
    EXPECT_EQ(r.error().where.line, line) << r.error().to_string();
    EXPECT_EQ(r.error().where.column, column) << r.error().to_string();
}

inline std::string extension(Format f) {
    return f == Format::Vrml ? ".wrl" : f == Format::X3d ? ".x3d" : ".x3dv";
}

inline Result<std::string> encode(const Scene& scene, Format format,
                                  Diagnostics* diagnostics = nullptr) {
    WriteOptions o;
    o.format = format;
    Diagnostics d;
    auto bytes = encode_scene(scene, o, d);
    if (!bytes) return std::move(bytes).error();
    if (diagnostics) *diagnostics = d;
    return std::string(bytes->begin(), bytes->end());
}

/// write -> read in `format`.
inline Result<Decoded> round_trip(const Scene& scene, Format format) {
    auto text = encode(scene, format);
    if (!text) return std::move(text).error();
    return read_text(*text, "roundtrip" + extension(format));
}

/// `inner` inside `depth` levels of `open` ... `close`: the deep-nesting inputs.
inline std::string nested(std::string_view open, std::string_view inner, std::string_view close,
                          int depth) {
    std::string out;
    for (int i = 0; i < depth; ++i) out += open;
    out += inner;
    for (int i = 0; i < depth; ++i) out += close;
    return out;
}

/// Reads `text` as `name` and writes it back in `format` on a thread with a small stack
/// (ROBUSTNESS.md V7): 1 MiB, 8 MiB under ASan, whose frames are several times larger.
/// About 2 KiB per nesting level in a release build (0.55 MiB for 256 levels), well
/// inside glibc's 8 MiB default. "" if the read, one shape and the write all succeed,
/// else what failed.
inline std::string read_and_write_on_a_small_stack(const std::string& text, const std::string& name,
                                                   Format format) {
    struct Job {
        const std::string* text;
        const std::string* name;
        Format format;
        std::string why;
    } job{&text, &name, format, "did not run"};
    pthread_attr_t attr;
    pthread_attr_init(&attr);
#if defined(__SANITIZE_ADDRESS__)
    pthread_attr_setstacksize(&attr, 8u << 20);
#else
    pthread_attr_setstacksize(&attr, 1u << 20);
#endif
    auto run = [](void* p) -> void* {
        Job* j = static_cast<Job*>(p);
        const auto r = read_text(*j->text, *j->name);
        if (!r)
            j->why = r.error().to_string();
        else if (r->scene.shapes.size() != 1)
            j->why = std::to_string(r->scene.shapes.size()) + " shapes, not 1";
        else if (const auto out = encode(r->scene, j->format); !out)
            j->why = out.error().to_string();
        else
            j->why.clear();
        return nullptr;
    };
    pthread_t thread;
    const int created = pthread_create(&thread, &attr, run, &job);
    if (created == 0) pthread_join(thread, nullptr);
    pthread_attr_destroy(&attr);
    if (created != 0) return "pthread_create failed: " + std::to_string(created);
    return job.why;
}

inline bool bits_equal(float a, float b) {
    return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b);
}

inline void expect_same_mesh(const Mesh& a, const Mesh& b, const std::string& what) {
    ASSERT_EQ(a.positions.size(), b.positions.size()) << what;
    ASSERT_EQ(a.indices, b.indices) << what;
    for (std::size_t i = 0; i < a.positions.size(); ++i) {
        ASSERT_TRUE(bits_equal(a.positions[i].x, b.positions[i].x) &&
                    bits_equal(a.positions[i].y, b.positions[i].y) &&
                    bits_equal(a.positions[i].z, b.positions[i].z))
            << what << " position " << i;
    }
    ASSERT_EQ(a.attributes.size(), b.attributes.size()) << what;
    for (std::size_t k = 0; k < a.attributes.size(); ++k) {
        const AttributeChannel& x = a.attributes[k];
        const AttributeChannel& y = b.attributes[k];
        EXPECT_EQ(x.name, y.name) << what;
        EXPECT_EQ(x.kind, y.kind) << what << " " << x.name;
        EXPECT_EQ(x.binding, y.binding) << what << " " << x.name;
        EXPECT_EQ(x.components, y.components) << what << " " << x.name;
        EXPECT_EQ(x.indices, y.indices) << what << " " << x.name;
        ASSERT_EQ(x.values.size(), y.values.size()) << what << " " << x.name;
        for (std::size_t i = 0; i < x.values.size(); ++i)
            ASSERT_TRUE(bits_equal(x.values[i], y.values[i]))
                << what << " " << x.name << " value " << i;
    }
}

/// Same shapes (count, meshes bit-exact, solid, creaseAngle, material colours).
inline void expect_same_shapes(const Scene& a, const Scene& b, const std::string& what) {
    ASSERT_EQ(a.shapes.size(), b.shapes.size()) << what;
    for (std::size_t s = 0; s < a.shapes.size(); ++s) {
        const Shape& x = a.shapes[s];
        const Shape& y = b.shapes[s];
        const std::string w = what + " shape " + std::to_string(s);
        expect_same_mesh(x.mesh, y.mesh, w);
        EXPECT_EQ(x.solid, y.solid) << w;
        EXPECT_EQ(x.crease_angle, y.crease_angle) << w;
        EXPECT_EQ(x.name, y.name) << w;
        if (x.material >= 0 && y.material >= 0) {
            const Material& m = a.materials[static_cast<std::size_t>(x.material)];
            const Material& n = b.materials[static_cast<std::size_t>(y.material)];
            EXPECT_EQ(m.base_color, n.base_color) << w;
            EXPECT_EQ(m.emissive, n.emissive) << w;
            EXPECT_EQ(m.specular, n.specular) << w;
        }
    }
}

inline bool have_program(const char* name) {
    const std::string cmd = std::string("command -v ") + name + " >/dev/null 2>&1";
    return std::system(cmd.c_str()) == 0;
}

/// Runs tovrmlx3d on a file; returns its stderr (it exits 0 even on errors).
inline std::string tovrmlx3d_stderr(const fs::path& file) {
    const fs::path err = file.string() + ".stderr";
    const std::string cmd =
        "tovrmlx3d '" + file.string() + "' > /dev/null 2> '" + err.string() + "'";
    const int rc = std::system(cmd.c_str());
    std::string text = read_file(err);
    if (rc != 0) text += "\n(exit status " + std::to_string(rc) + ")";
    return text;
}

/// The VRML/X3D files of ../shared/models (empty if absent).
inline std::vector<fs::path> shared_models() {
    std::vector<fs::path> out;
    const fs::path root(MESHPOST_SHARED_MODELS_DIR);
    std::error_code ec;
    for (const char* dir : {"castle-engine-demo-models", "assimp-testmodels/WRL"}) {
        if (!fs::is_directory(root / dir, ec)) continue;
        for (auto it = fs::recursive_directory_iterator(root / dir, ec);
             it != fs::recursive_directory_iterator(); it.increment(ec)) {
            const std::string n = it->path().filename().string();
            auto ends = [&](const char* s) {
                const std::size_t k = std::strlen(s);
                return n.size() >= k && n.compare(n.size() - k, k, s) == 0;
            };
            if (ends(".wrl") || ends(".x3d") || ends(".x3d.gz") || ends(".x3dv") || ends(".wrz") ||
                ends(".wrl.gz") || ends(".x3dv.gz"))
                out.push_back(it->path());
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

/// Every fixture that must parse.
inline std::vector<std::string> good_fixtures() {
    return {"wrl/all_fields.wrl",     "wrl/tetra.wrl",      "wrl/ccw_false.wrl",
            "wrl/ccw_true_twin.wrl",  "wrl/concave.wrl",    "wrl/def_use.wrl",
            "wrl/passthrough.wrl",    "wrl/lod.wrl",        "x3d/all_fields.x3dv",
            "x3d/triangle_sets.x3dv", "x3d/all_fields.x3d", "x3d/triangle_sets.x3d"};
}

}  // namespace vrmltest
