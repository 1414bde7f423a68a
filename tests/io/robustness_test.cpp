// SPDX-License-Identifier: Apache-2.0
// Robustness (issue #8): the fuzz findings replayed as regressions, the Draco
// decode budget (ROBUSTNESS.md D3), Draco's OBJ decoder guarded against bad face
// indices, and what an empty scene becomes in glTF.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "io/gltf/glb.h"
#include "io/sandbox/decode_guard.h"
#include "io_helpers.h"
#include "mesh_equal.h"
#include "meshpost/meshpost.h"

namespace meshpost::test {
namespace {

using json = nlohmann::json;

const fs::path kRegressions = fs::path(MESHPOST_SOURCE_DIR) / "tests" / "regressions";

Result<Decoded> read_bytes_as(const std::vector<std::uint8_t>& bytes, Format format,
                              const std::string& name = "input") {
    ReadOptions ro;
    ro.format = format;
    return read_scene(bytes, name, ro);
}

Result<Decoded> read_text_as(const std::string& text, Format format,
                             const std::string& name = "input") {
    return read_bytes_as(std::vector<std::uint8_t>(text.begin(), text.end()), format, name);
}

// The format each fuzz target forces (tests/fuzz/fuzz_main.cpp) and the one it
// writes and reads back after a successful parse.
struct TargetFormats {
    Format read, write;
};
const std::map<std::string, TargetFormats> kTargets = {
    {"vrml", {Format::Vrml, Format::Vrml}},    {"x3dv", {Format::X3dv, Format::X3dv}},
    {"x3d", {Format::X3d, Format::X3d}},       {"gzip", {Format::Auto, Format::Vrml}},
    {"drc", {Format::Drc, Format::Drc}},       {"gltf", {Format::Auto, Format::Glb}},
    {"obj", {Format::Obj, Format::Obj}},       {"ply", {Format::Ply, Format::Ply}},
    {"off", {Format::Off, Format::Off}},       {"stl", {Format::Stl, Format::Stl}},
    {"pipeline", {Format::Auto, Format::Glb}},
};

TEST(Regressions, EveryFuzzFindingGivesItsExpectedResult) {
    std::map<std::string, std::string> expected;
    std::ifstream in(kRegressions / "EXPECTED");
    ASSERT_TRUE(in) << "tests/regressions/EXPECTED is missing";
    for (std::string line; std::getline(in, line);) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ls(line);
        std::string file, result;
        ls >> file >> result;
        expected[file] = result;
    }
    std::size_t replayed = 0;
    for (const auto& dir : fs::directory_iterator(kRegressions)) {
        if (!dir.is_directory()) continue;
        const std::string target = dir.path().filename().string();
        ASSERT_TRUE(kTargets.count(target)) << "no fuzz target named " << target;
        const TargetFormats formats = kTargets.at(target);
        for (const auto& f : fs::directory_iterator(dir.path())) {
            const std::string key = target + "/" + f.path().filename().string();
            SCOPED_TRACE(key);
            ASSERT_TRUE(expected.count(key))
                << "add an expectation line to tests/regressions/EXPECTED";
            const auto bytes = read_bytes(f.path());
            ReadOptions ro;
            ro.format = formats.read;
            ro.limits.max_faces = 100000;  // the fuzz targets' limits
            ro.limits.max_vertices = 100000;
            ro.limits.max_decode_memory = 256ull << 20;
            const auto t0 = std::chrono::steady_clock::now();
            auto d = read_scene(bytes, key, ro);
            const double secs =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            EXPECT_LT(secs, 30.0) << "not a hang, but far too slow for a tiny input";
            ++replayed;
            if (!d) {
                EXPECT_EQ(to_string(d.error().code), expected[key]) << d.error().to_string();
                EXPECT_FALSE(d.error().where.file.empty());
                continue;
            }
            EXPECT_EQ(expected[key], "ok");
            for (const Shape& s : d->scene.shapes) EXPECT_TRUE(validate(s.mesh));
            WriteOptions wo;
            wo.format = formats.write;
            Diagnostics diags;
            auto out = encode_scene(d->scene, wo, diags);
            if (!out) continue;  // e.g. nothing a mesh format can hold
            ReadOptions back;
            back.format = formats.write;
            auto again = read_scene(*out, key + ".out", back);
            ASSERT_TRUE(again) << again.error().to_string();
            EXPECT_LE(again->scene.face_count(), d->scene.face_count());
        }
    }
    EXPECT_EQ(replayed, expected.size()) << "EXPECTED names files that are not there";
}

// D3: a 62-byte .drc for which Draco 1.5.5's sequential decoder allocates 4.5 GB.
TEST(DecodeBudget, HugeDracoAllocationIsALimitErrorNotAnOutOfMemory) {
    const auto bytes =
        read_bytes(kRegressions / "drc" / "oom-10ee3fecae7ab8c6ad1b77c40ae93674e8b02237");
    ASSERT_EQ(bytes.size(), 62u);
    for (const std::uint64_t budget : {std::uint64_t{64} << 20, std::uint64_t{2} << 30}) {
        ReadOptions ro;
        ro.format = Format::Drc;
        ro.limits.max_decode_memory = budget;
        const auto t0 = std::chrono::steady_clock::now();
        auto d = read_scene(bytes, "oom.drc", ro);
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ASSERT_FALSE(d);
        EXPECT_EQ(d.error().code, ErrorCode::LimitExceeded) << d.error().to_string();
        EXPECT_NE(d.error().message.find("--max-decode-memory"), std::string::npos);
        EXPECT_EQ(d.error().where.file, "oom.drc");
        EXPECT_LT(secs, 20.0);
    }
    // Neither this process nor the children ever held the 4.5 GB.
    rusage self{}, children{};
    getrusage(RUSAGE_SELF, &self);
    getrusage(RUSAGE_CHILDREN, &children);
    EXPECT_LT(self.ru_maxrss, 3L << 20) << "KiB";
    EXPECT_LT(children.ru_maxrss, 3L << 20) << "KiB";
}

TEST(DecodeBudget, CliExitsWithTheLimitCodeAndWritesNothing) {
    // ROBUSTNESS.md: under prlimit, the exit is the documented limit code, never 134/137/139.
    const TempDir tmp;
    const fs::path out = tmp.path / "out.glb";
    // A sanitizer build reserves terabytes of address space, so no --as cap then.
#if defined(__SANITIZE_ADDRESS__)
    constexpr bool kSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
    constexpr bool kSanitizer = true;
#else
    constexpr bool kSanitizer = false;
#endif
#else
    constexpr bool kSanitizer = false;
#endif
    const std::string cap =
        kSanitizer ? "prlimit --cpu=120 " : "prlimit --as=8589934592 --cpu=120 ";
    const auto r =
        run(cap + quote(MESHPOST_CLI) + " refine " +
            quote(kRegressions / "drc" / "oom-10ee3fecae7ab8c6ad1b77c40ae93674e8b02237") + " -o " +
            quote(out) + " 2>&1");
    ASSERT_TRUE(WIFEXITED(r.status)) << r.out;
    EXPECT_EQ(WEXITSTATUS(r.status), 5) << r.out;
    EXPECT_NE(r.out.find("error[LIMIT]"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out));
}

TEST(DecodeBudget, GoodDracoFilesDecodeTheSameIsolatedOrNot) {
    // A real mesh written by us as .drc: isolation changes nothing in the result.
    const Scene s = Scene::from_mesh(uv_sphere(20, 30), "sphere");
    WriteOptions wo;
    wo.format = Format::Drc;
    Diagnostics diags;
    auto drc = encode_scene(s, wo, diags);
    ASSERT_TRUE(drc) << drc.error().to_string();
    ReadOptions isolated, inproc;
    isolated.format = inproc.format = Format::Drc;
    inproc.limits.isolate_decoders = false;
    auto a = read_scene(*drc, "a.drc", isolated);
    auto b = read_scene(*drc, "b.drc", inproc);
    ASSERT_TRUE(a) << a.error().to_string();
    ASSERT_TRUE(b) << b.error().to_string();
    const Mesh& ma = a->scene.shapes.at(0).mesh;
    const Mesh& mb = b->scene.shapes.at(0).mesh;
    expect_same_mesh(ma, mb);
    EXPECT_EQ(a->diagnostics.size(), b->diagnostics.size());
}

TEST(DecodeBudget, GlbWithDracoPayloadIsProbedInTheChild) {
    // The same 62-byte payload inside a KHR_draco_mesh_compression primitive.
    const auto payload =
        read_bytes(kRegressions / "drc" / "oom-10ee3fecae7ab8c6ad1b77c40ae93674e8b02237");
    const std::string gltf = R"({"asset":{"version":"2.0"},
      "extensionsUsed":["KHR_draco_mesh_compression"],
      "extensionsRequired":["KHR_draco_mesh_compression"],
      "buffers":[{"byteLength":62}],
      "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":62}],
      "accessors":[{"componentType":5125,"count":3,"type":"SCALAR"},
                   {"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":1},"indices":0,
        "extensions":{"KHR_draco_mesh_compression":{"bufferView":0,"attributes":{"POSITION":0}}}}]}],
      "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0})";
    const auto glb = detail::build_glb(gltf, payload);
    ReadOptions ro;
    ro.limits.max_decode_memory = 128ull << 20;
    auto d = read_scene(glb, "pc.glb", ro);
    ASSERT_FALSE(d);
    EXPECT_EQ(d.error().code, ErrorCode::Parse) << d.error().to_string();
    EXPECT_NE(
        d.error().message.find("/meshes/0/primitives/0/extensions/KHR_draco_mesh_compression"),
        std::string::npos)
        << d.error().message;
    // A good Draco GLB reads the same through the child as in this process, and
    // the payload is decoded in a child only when isolation is on.
    const Scene s = Scene::from_mesh(uv_sphere(), "sphere");
    WriteOptions wo;
    wo.format = Format::Glb;
    wo.draco = true;
    Diagnostics diags;
    auto good = encode_scene(s, wo, diags);
    ASSERT_TRUE(good) << good.error().to_string();
    auto child_faults = [] {
        rusage u{};
        getrusage(RUSAGE_CHILDREN, &u);
        return u.ru_minflt;
    };
    const long before = child_faults();
    auto isolated = read_scene(*good, "s.glb", ro);
    const long after_isolated = child_faults();
    ro.limits.isolate_decoders = false;
    auto inproc = read_scene(*good, "s.glb", ro);
    const long after_inproc = child_faults();
    ASSERT_TRUE(isolated) << isolated.error().to_string();
    ASSERT_TRUE(inproc) << inproc.error().to_string();
    EXPECT_EQ(isolated->scene.face_count(), s.face_count());
    EXPECT_EQ(isolated->scene.shapes.at(0).mesh.indices, inproc->scene.shapes.at(0).mesh.indices);
    EXPECT_GT(after_isolated, before) << "no child process ran";
    EXPECT_EQ(after_inproc, after_isolated) << "a child ran although isolation was off";
}

detail::ReadContext context(const ReadOptions& ro, Diagnostics& diags) {
    return detail::ReadContext{"guarded.bin", {}, &ro, &diags};
}

TEST(DecodeGuard, ChildResultAndDiagnosticsComeBack) {
    const ReadOptions ro;
    Diagnostics diags;
    const auto ctx = context(ro, diags);
    auto r = detail::run_guarded(
        [](const detail::ReadContext& c) -> Result<std::vector<std::uint8_t>> {
            c.report(Diagnostic::Kind::Repair, "welded 3 vertices", c.at(4, 2));
            // Every kind, the last one included, survives the trip.
            c.report(Diagnostic::Kind::Warning, "DEF shadows an earlier one", c.at(7, 1));
            return std::vector<std::uint8_t>{1, 2, 3, 250};
        },
        ctx, "Test");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(*r, (std::vector<std::uint8_t>{1, 2, 3, 250}));
    ASSERT_EQ(diags.size(), 2u);
    EXPECT_EQ(diags[0].kind, Diagnostic::Kind::Repair);
    EXPECT_EQ(diags[0].message, "welded 3 vertices");
    EXPECT_EQ(diags[0].where.line, 4u);
    EXPECT_EQ(diags[0].where.column, 2u);
    EXPECT_EQ(diags[1].kind, Diagnostic::Kind::Warning);
    EXPECT_EQ(diags[1].where.line, 7u);
}

TEST(DecodeGuard, ChildErrorComesBackAsIs) {
    const ReadOptions ro;
    Diagnostics diags;
    auto r = detail::run_guarded(
        [](const detail::ReadContext& c) -> Result<std::vector<std::uint8_t>> {
            return make_error(ErrorCode::Parse, "bad thing", c.at_byte(77));
        },
        context(ro, diags), "Test");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
    EXPECT_EQ(r.error().message, "bad thing");
    EXPECT_TRUE(r.error().where.has_byte_offset);
    EXPECT_EQ(r.error().where.byte_offset, 77u);
}

TEST(DecodeGuard, CrashInTheChildIsAnErrorInTheParent) {
    const ReadOptions ro;
    Diagnostics diags;
    auto r = detail::run_guarded(
        [](const detail::ReadContext&) -> Result<std::vector<std::uint8_t>> {
            ::signal(SIGSEGV, SIG_DFL);  // as a decoder bug would, without the sanitizer report
            ::raise(SIGSEGV);
            return std::vector<std::uint8_t>{};
        },
        context(ro, diags), "Test");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse) << r.error().to_string();
    EXPECT_NE(r.error().message.find("Test decoder crashed"), std::string::npos)
        << r.error().message;
}

TEST(DecodeGuard, EndlessLoopInTheChildHitsTheCpuBudget) {
    ReadOptions ro;
    ro.limits.max_decode_seconds = 1;
    Diagnostics diags;
    const auto t0 = std::chrono::steady_clock::now();
    auto r = detail::run_guarded(
        [](const detail::ReadContext&) -> Result<std::vector<std::uint8_t>> {
            volatile std::uint64_t x = 0;
            for (;;) x = x + 1;
        },
        context(ro, diags), "Test");
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded) << r.error().to_string();
    EXPECT_NE(r.error().message.find("--max-decode-seconds"), std::string::npos);
    EXPECT_LT(secs, 10.0);
}

TEST(DecodeGuard, AllocationOverBudgetInTheChildIsALimitError) {
    ReadOptions ro;
    ro.limits.max_decode_memory = 32ull << 20;
    Diagnostics diags;
    auto r = detail::run_guarded(
        [](const detail::ReadContext&) -> Result<std::vector<std::uint8_t>> {
            std::vector<std::uint8_t> big(std::size_t{1} << 30, 1);  // 1 GiB
            return std::vector<std::uint8_t>{big[12345]};
        },
        context(ro, diags), "Test");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded) << r.error().to_string();
}

TEST(DecodeGuard, WorksFromManyThreadsAtOnce) {
#if defined(__SANITIZE_ADDRESS__)
    // gcc 12's libasan is not fork-safe while other threads allocate: a child can
    // block on an allocator lock (the guard then kills it after its wall-clock bound).
    GTEST_SKIP() << "fork from many allocating threads deadlocks inside libasan";
#endif
    ReadOptions ro;
    std::vector<std::thread> threads;
    std::vector<int> ok(8, 0);
    for (int t = 0; t < 8; ++t)
        threads.emplace_back([&, t] {
            Diagnostics diags;
            for (int k = 0; k < 5; ++k) {
                auto r = detail::run_guarded(
                    [t, k](const detail::ReadContext&) -> Result<std::vector<std::uint8_t>> {
                        return std::vector<std::uint8_t>(1000 + t, static_cast<std::uint8_t>(k));
                    },
                    context(ro, diags), "Test");
                if (r && r->size() == std::size_t{1000} + static_cast<std::size_t>(t) &&
                    (*r)[999] == k)
                    ++ok[t];
            }
        });
    for (auto& th : threads) th.join();
    for (int t = 0; t < 8; ++t) EXPECT_EQ(ok[t], 5) << "thread " << t;
}

// The OBJ reader checks every face index, naming line and column (Draco's ObjDecoder,
// the former reader, used them unchecked).
TEST(ObjIndices, BadFaceIndicesAreParseErrorsWithLineAndColumn) {
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    struct Case {
        std::string text;
        std::uint32_t line, column;
        std::string says;
    };
    const std::vector<Case> cases = {
        {"f 6 6 6", 1, 3, "index 6 is past the 0 vertices"},
        {tri + "f 1 2 4\n", 4, 7, "index 4 is past the 3 vertices"},
        {tri + "f 1 2 3\nf -1 -2 -4\n", 5, 9, "index -4 reaches before the first of the 3"},
        {"f -1 -2 -3\n" + tri, 1, 3, "reaches before the first of the 0"},
        {tri + "vt 0 0\nf 1/2 2/1 3/1\n", 5, 5, "texture coordinate index 2 is past the 1"},
        {tri + "vn 0 0 1\nf 1//1 2//1 3//-2\n", 5, 16, "normal index -2"},
        {tri + "f 1 2 3 x\n", 4, 9, "face entry: an index expected"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.text);
        auto d = read_text_as(c.text, Format::Obj, "bad.obj");
        ASSERT_FALSE(d);
        EXPECT_EQ(d.error().code, ErrorCode::Parse);
        EXPECT_EQ(d.error().where.file, "bad.obj");
        EXPECT_EQ(d.error().where.line, c.line);
        EXPECT_EQ(d.error().where.column, c.column);
        EXPECT_NE(d.error().message.find(c.says), std::string::npos) << d.error().message;
    }
}

TEST(ObjIndices, ValidIndexFormsStillRead) {
    const std::string text =
        "# quad with all index forms\n"
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "vn 0 0 1\n"
        "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
        "f -4//-1 -3//-1 -2//-1\n"
        "f\t1 3 4\r\n";
    auto d = read_text_as(text, Format::Obj, "ok.obj");
    ASSERT_TRUE(d) << d.error().to_string();
    const Mesh& m = d->scene.shapes.at(0).mesh;
    EXPECT_EQ(m.face_count(), 4u);
    EXPECT_EQ(m.vertex_count(), 4u);
    EXPECT_NE(m.find("TEXCOORD_0"), nullptr);
    EXPECT_NE(m.find("NORMAL"), nullptr);
}

// V19: an empty scene is valid; its glTF must be valid too (no empty arrays).
TEST(EmptyScene, GltfOutputPassesTheKhronosValidator) {
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) GTEST_SKIP() << missing;
    auto d = read_text_as("#VRML V2.0 utf8\nGroup { children [ Group { } ] }\n", Format::Vrml,
                          "empty.wrl");
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_EQ(d->scene.face_count(), 0u);
    const TempDir tmp;
    for (const char* name : {"empty.glb", "empty.gltf"}) {
        SCOPED_TRACE(name);
        auto w = write_scene(d->scene, tmp.path / name);
        ASSERT_TRUE(w) << w.error().to_string();
        const auto r = run_node("validate-gltf.mjs", quote(tmp.path / name));
        EXPECT_EQ(r.status, 0) << r.out;
        const json v = json::parse(r.out, nullptr, false);
        ASSERT_TRUE(v.is_object()) << r.out;
        EXPECT_EQ(v.value("errors", -1), 0) << r.out;
        EXPECT_EQ(v.value("warnings", -1), 0) << r.out;
        auto back = read_scene(tmp.path / name);
        ASSERT_TRUE(back) << back.error().to_string();
        EXPECT_EQ(back->scene.face_count(), 0u);
    }
}

}  // namespace
}  // namespace meshpost::test

namespace meshpost::test {
namespace {

// V10: DEF/USE doubling 30 levels deep: 2^30 instances of one triangle.
std::string doubling_chain(int levels) {
    std::string s =
        "#VRML V2.0 utf8\nDEF A0 Shape { geometry IndexedFaceSet { coord Coordinate "
        "{ point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }\n";
    for (int i = 1; i <= levels; ++i)
        s += "DEF A" + std::to_string(i) + " Group { children [ USE A" + std::to_string(i - 1) +
             " USE A" + std::to_string(i - 1) + " ] }\n";
    return s + "Transform { children USE A" + std::to_string(levels) + " }\n";
}

TEST(Catalogue, V10DefUseDoublingKeepsSharingAndLimitsUnsharing) {
    auto d = read_text_as(doubling_chain(30), Format::Vrml, "dag.wrl");
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_EQ(d->scene.shapes.size(), 1u) << "sharing kept: one shape";
    const TempDir tmp;
    const auto t0 = std::chrono::steady_clock::now();
    // Formats that keep DEF/USE write it as is.
    for (const char* ok : {"dag.wrl", "dag.x3d", "dag.x3dv"}) {
        auto w = write_scene(d->scene, tmp.path / ok);
        ASSERT_TRUE(w) << ok << ": " << w.error().to_string();
        auto back = read_scene(tmp.path / ok);
        ASSERT_TRUE(back) << back.error().to_string();
        EXPECT_EQ(back->scene.shapes.size(), 1u);
    }
    // glTF (a forest) and single-mesh formats would need 2^30 copies: a limit error
    // before anything is allocated, and no file.
    for (const char* bad : {"dag.glb", "dag.gltf", "dag.obj", "dag.ply", "dag.drc"}) {
        auto w = write_scene(d->scene, tmp.path / bad);
        ASSERT_FALSE(w) << bad;
        EXPECT_EQ(w.error().code, ErrorCode::LimitExceeded) << w.error().to_string();
        EXPECT_NE(w.error().message.find("DEF/USE"), std::string::npos) << w.error().message;
        EXPECT_FALSE(fs::exists(tmp.path / bad));
    }
    auto flat = flatten(d->scene, {.keep_attributes = false});
    ASSERT_FALSE(flat);
    EXPECT_EQ(flat.error().code, ErrorCode::LimitExceeded);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(secs, 20.0);
    // A short chain is still unshared for glTF and flattened for OBJ. Every DEF at
    // the top level is an instance too: 1 + 2 + ... + 2^8 from the DEFs, 2^8 from the USE.
    auto small = read_text_as(doubling_chain(8), Format::Vrml, "dag8.wrl");
    ASSERT_TRUE(small);
    auto flat8 = flatten(small->scene, {.keep_attributes = false});
    ASSERT_TRUE(flat8) << flat8.error().to_string();
    EXPECT_EQ(flat8->face_count(), 511u + 256u);
    ASSERT_TRUE(write_scene(small->scene, tmp.path / "dag8.glb"));
    auto back = read_scene(tmp.path / "dag8.glb");
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_EQ(flatten(back->scene, {.keep_attributes = false}).value().face_count(), 511u + 256u);
}

TEST(Catalogue, V5InvalidUtf8InStringsGivesValidGltfAndSaysSo) {
    const std::string text =
        "#VRML V2.0 utf8\nWorldInfo { title \"caf\xe9 \xc3\x28\" }\n"
        "DEF Caf\xc3\xa9 Shape { geometry IndexedFaceSet { coord Coordinate "
        "{ point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] } }\n";
    auto d = read_text_as(text, Format::Vrml, "latin1.wrl");
    ASSERT_TRUE(d) << d.error().to_string();
    TempDir tmp;
    auto w = write_scene(d->scene, tmp.path / "latin1.gltf");
    ASSERT_TRUE(w) << w.error().to_string();
    bool said = false;
    for (const Diagnostic& g : *w) said = said || g.message.find("UTF-8") != std::string::npos;
    EXPECT_TRUE(said) << "the replacement is reported";
    const std::string out = [&] {
        std::ifstream in(tmp.path / "latin1.gltf");
        return std::string(std::istreambuf_iterator<char>(in), {});
    }();
    const json j = json::parse(out);  // strict: throws on invalid UTF-8
    EXPECT_NE(out.find("Caf\xc3\xa9"), std::string::npos) << "valid UTF-8 names are kept";
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) GTEST_SKIP() << missing;
    const auto r = run_node("validate-gltf.mjs", quote(tmp.path / "latin1.gltf"));
    EXPECT_EQ(r.status, 0) << r.out;
}

}  // namespace
}  // namespace meshpost::test

namespace meshpost::test {
namespace {

// A one-triangle GLB (positions + uint16 indices) with `patch` applied to its JSON.
std::vector<std::uint8_t> triangle_glb(const std::function<void(json&)>& patch) {
    std::vector<std::uint8_t> bin(44, 0);
    const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::uint16_t idx[3] = {0, 1, 2};
    std::memcpy(bin.data(), pos, sizeof pos);
    std::memcpy(bin.data() + 36, idx, sizeof idx);
    json j = json::parse(R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":44}],
      "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},
                     {"buffer":0,"byteOffset":36,"byteLength":6}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                    "min":[0,0,0],"max":[1,1,0]},
                   {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
      "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0})");
    patch(j);
    return detail::build_glb(j.dump(), bin);
}

TEST(Catalogue, G9UnsupportedRequiredExtensionIsRefused) {
    auto plain = read_scene(triangle_glb([](json&) {}), "ok.glb");
    ASSERT_TRUE(plain) << plain.error().to_string();
    auto d = read_scene(triangle_glb([](json& j) {
                            j["extensionsUsed"] = {"EXT_not_a_thing"};
                            j["extensionsRequired"] = {"EXT_not_a_thing"};
                        }),
                        "g9.glb");
    ASSERT_FALSE(d);
    EXPECT_EQ(d.error().code, ErrorCode::Unsupported) << d.error().to_string();
    EXPECT_NE(d.error().message.find("/extensionsRequired"), std::string::npos);
    EXPECT_NE(d.error().message.find("EXT_not_a_thing"), std::string::npos);
}

TEST(Catalogue, G7SparseAccessorIsAnErrorNamingIt) {
    auto d = read_scene(triangle_glb([](json& j) {
                            j["accessors"][0]["sparse"] = {
                                {"count", 5},
                                {"indices", {{"bufferView", 1}, {"componentType", 5123}}},
                                {"values", {{"bufferView", 0}}}};
                        }),
                        "g7.glb");
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("/accessors/0/sparse"), std::string::npos)
        << d.error().to_string();
}

Result<Refined> refine_text(const std::string& wrl, Diagnostics& diags) {
    auto d = read_text_as(wrl, Format::Vrml, "t.wrl");
    if (!d) return std::move(d).error();
    diags = d->diagnostics;
    RefineOptions o;
    o.levels = 1;
    o.uniform = true;
    return refine(d->scene.shapes.at(0).mesh, o);
}

bool mentions(const Diagnostics& diags, const std::string& what) {
    for (const Diagnostic& d : diags)
        if (d.message.find(what) != std::string::npos) return true;
    return false;
}

TEST(Catalogue, T4MoebiusStripIsCutAtItsOrientationSeamAndSaysSo) {
    // 8 quads around a half-twisted band: one edge joins faces of opposite orientation.
    std::string pts, idx;
    const int n = 8;
    for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        for (const double w : {-0.3, 0.3})
            pts += std::to_string(std::cos(a) * (1 + w * std::cos(a / 2))) + " " +
                   std::to_string(std::sin(a) * (1 + w * std::cos(a / 2))) + " " +
                   std::to_string(w * std::sin(a / 2)) + ", ";
    }
    for (int i = 0; i < n; ++i) {
        const int a0 = 2 * i, a1 = 2 * i + 1, j = (i + 1) % n;
        const int b0 = j ? 2 * j : 1, b1 = j ? 2 * j + 1 : 0;  // the twist swaps sides
        idx += std::to_string(a0) + " " + std::to_string(b0) + " " + std::to_string(a1) + " -1 " +
               std::to_string(a1) + " " + std::to_string(b0) + " " + std::to_string(b1) + " -1 ";
    }
    Diagnostics diags;
    auto r = refine_text(
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate "
        "{ point [" +
            pts + "] } coordIndex [" + idx + "] } }\n",
        diags);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->mesh.face_count(), 4u * 16u);
    EXPECT_TRUE(validate(r->mesh));
    bool cut = false;
    for (const Diagnostic& d : r->stats.diagnostics)
        cut = cut || (d.kind == Diagnostic::Kind::Repair &&
                      d.message.find("inconsistently oriented") != std::string::npos);
    EXPECT_TRUE(cut) << "the orientation seam is cut and reported";
}

TEST(Catalogue, T7DuplicateFacesAreKeptAsSeparateSheetsAndReported) {
    Diagnostics diags;
    auto r = refine_text(
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate "
        "{ point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1 0 1 2 -1] } }\n",
        diags);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->mesh.face_count(), 8u) << "both copies refined, none dropped";
    EXPECT_TRUE(validate(r->mesh));
    EXPECT_TRUE(mentions(r->stats.diagnostics, "non-manifold"));
}

TEST(Catalogue, V18IndexedFaceSetWithoutCoordIsPassedThroughAndReported) {
    auto d = read_text_as(
        "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coordIndex [0 1 2 -1] } }\n",
        Format::Vrml, "nocoord.wrl");
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_EQ(d->scene.shapes.size(), 0u);
    EXPECT_TRUE(mentions(d->diagnostics, "no coord"));
    const TempDir tmp;
    ASSERT_TRUE(write_scene(d->scene, tmp.path / "out.wrl"));
    auto back = read_scene(tmp.path / "out.wrl");
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_TRUE(mentions(back->diagnostics, "no coord")) << "still there, still reported";
}

}  // namespace
}  // namespace meshpost::test
