// SPDX-License-Identifier: Apache-2.0
// Shared helpers for the Draco / glTF / simple-format tests: generated shapes, the
// shared models, temporary directories and the external checkers (draco_decoder,
// node + npm draco3d / gltf-validator from tools/checks/node).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "helpers.h"
#include "meshpost/meshpost.h"

namespace meshpost::test {

namespace fs = std::filesystem;

inline const fs::path kModels = MESHPOST_SHARED_MODELS_DIR;
inline const fs::path kNodeTools = MESHPOST_NODE_TOOLS_DIR;
inline const fs::path kToolsDir = fs::path(MESHPOST_SOURCE_DIR) / "tools";

#define MESHPOST_SKIP_WITHOUT(path)     \
    if (!std::filesystem::exists(path)) \
    GTEST_SKIP() << "shared model " << (path) << " is absent (../shared/models not installed)"

/// A fresh empty directory under the system temp dir, removed by the destructor.
struct TempDir {
    fs::path path;
    TempDir() {
        std::random_device rd;
        path = fs::temp_directory_path() /
               ("meshpost-test-" + std::to_string(rd()) + std::to_string(rd()));
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
};

inline std::string quote(const fs::path& p) {
    std::string out = "'";
    for (const char c : p.string()) {
        if (c == '\'')
            out += "'\\''";
        else
            out += c;
    }
    return out + "'";
}

struct CommandResult {
    int status = -1;  ///< as pclose() returns it
    std::string out;
    /// The command's exit code; -1 if it did not exit normally (a signal) or did not run.
    int exit_code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
};

/// Runs a shell command, capturing stdout (stderr goes to the test log).
inline CommandResult run(const std::string& command) {
    CommandResult r;
    FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) return r;
    std::array<char, 4096> buf{};
    std::size_t n = 0;
    while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
    r.status = ::pclose(pipe);
    return r;
}

/// Empty if node and the npm module are ready, else the message telling what to run.
inline std::string node_tools_missing(const char* module) {
    if (run("command -v node >/dev/null 2>&1").status != 0)
        return "node is not installed: run tools/setup.sh";
    if (!fs::exists(kNodeTools / "node_modules" / module))
        return std::string("npm module ") + module + " is missing in " + kNodeTools.string() +
               ": run tools/setup.sh";
    return {};
}

/// `node tools/checks/node/<script> args...` with cwd = tools/checks/node.
inline CommandResult run_node(const std::string& script, const std::string& args) {
    return run("cd " + quote(kNodeTools) + " && node " + quote(kNodeTools / script) + " " + args);
}

/// `scene` encoded in memory with `options` and read back under the file name `name`
/// (its extension names the format to the reader's messages).
inline Result<Decoded> encode_and_read(const Scene& scene, const WriteOptions& options,
                                       const std::string& name) {
    Diagnostics diagnostics;
    auto bytes = encode_scene(scene, options, diagnostics);
    if (!bytes) return std::move(bytes).error();
    return read_scene(std::span<const std::uint8_t>(*bytes), name);
}

inline std::vector<std::uint8_t> read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const fs::path& p, std::span<const std::uint8_t> bytes) {
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
}

/// A closed UV sphere (rings x segments), CCW outside, with per-vertex NORMAL and a
/// per-corner TEXCOORD_0 that has a seam at u = 0/1.
inline Mesh uv_sphere(int rings = 12, int segments = 16, float radius = 2.0f) {
    Mesh m;
    AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, {}, {}};
    AttributeChannel uv{"TEXCOORD_0", AttributeKind::TexCoord, Binding::PerCorner, 2, {}, {}};
    const float pi = 3.14159265f;
    m.positions.push_back({0, 0, radius});
    n.values.insert(n.values.end(), {0, 0, 1});
    for (int r = 1; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const float th = pi * r / rings, ph = 2 * pi * s / segments;
            const Vec3f d{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
            m.positions.push_back({radius * d.x, radius * d.y, radius * d.z});
            n.values.insert(n.values.end(), {d.x, d.y, d.z});
        }
    m.positions.push_back({0, 0, -radius});
    n.values.insert(n.values.end(), {0, 0, -1});
    const auto south = static_cast<std::uint32_t>(m.positions.size() - 1);
    // UV values: (s, r) grid with s = 0..segments (segments+1 columns: the seam).
    auto uv_id = [&](int r, int s) { return static_cast<std::uint32_t>(r * (segments + 1) + s); };
    for (int r = 0; r <= rings; ++r)
        for (int s = 0; s <= segments; ++s)
            uv.values.insert(uv.values.end(), {float(s) / segments, 1.0f - float(r) / rings});
    auto vid = [&](int r, int s) {
        if (r == 0) return 0u;
        if (r == rings) return south;
        return static_cast<std::uint32_t>(1 + (r - 1) * segments + (s % segments));
    };
    auto tri = [&](int r0, int s0, int r1, int s1, int r2, int s2) {
        m.indices.insert(m.indices.end(), {vid(r0, s0), vid(r1, s1), vid(r2, s2)});
        uv.indices.insert(uv.indices.end(), {uv_id(r0, s0), uv_id(r1, s1), uv_id(r2, s2)});
    };
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            // Outward CCW: (r,s) -> (r+1,s) -> (r+1,s+1) with z up and theta down.
            if (r != rings - 1) tri(r, s, r + 1, s, r + 1, s + 1);
            if (r != 0) tri(r, s, r + 1, s + 1, r, s + 1);
        }
    m.attributes.push_back(std::move(n));
    m.attributes.push_back(std::move(uv));
    return m;
}

inline std::array<double, 3> face_centroid(const Mesh& m, std::size_t f) {
    const auto t = m.face(f);
    std::array<double, 3> c{0, 0, 0};
    for (const std::uint32_t i : t) {
        c[0] += m.positions[i].x / 3.0;
        c[1] += m.positions[i].y / 3.0;
        c[2] += m.positions[i].z / 3.0;
    }
    return c;
}

/// For every face of `b`, the face of `a` with the nearest centroid must have a
/// normal pointing the same way (Draco reorders faces and rotates corners).
inline void expect_same_orientation(const Mesh& a, const Mesh& b) {
    std::size_t flipped = 0;
    for (std::size_t fb = 0; fb < b.face_count(); ++fb) {
        const auto cb = face_centroid(b, fb);
        double best = 1e300;
        std::size_t best_f = 0;
        for (std::size_t fa = 0; fa < a.face_count(); ++fa) {
            const auto ca = face_centroid(a, fa);
            const double d = (ca[0] - cb[0]) * (ca[0] - cb[0]) + (ca[1] - cb[1]) * (ca[1] - cb[1]) +
                             (ca[2] - cb[2]) * (ca[2] - cb[2]);
            if (d < best) best = d, best_f = fa;
        }
        const auto na = face_normal(a, best_f), nb = face_normal(b, fb);
        if (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2] <= 0) ++flipped;
    }
    EXPECT_EQ(flipped, 0u) << "faces whose orientation differs from the input";
}

inline bool has_diagnostic(const Diagnostics& d, Diagnostic::Kind kind, const std::string& word) {
    for (const auto& x : d)
        if (x.kind == kind && x.message.find(word) != std::string::npos) return true;
    return false;
}

inline std::span<const std::uint8_t> as_bytes(const std::string& s) {
    return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

}  // namespace meshpost::test
