// SPDX-License-Identifier: Apache-2.0
// three.js's VRMLLoader (an independent VRML97 parser, npm `three` installed by
// tools/setup.sh) reads our refined VRML output with the face counts we wrote.
// (Its parser has no PROTO support, so fixtures with PROTOs are left out.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io_helpers.h"
#include "meshpost/io.h"
#include "meshpost/refine.h"

namespace fs = std::filesystem;
using namespace meshpost;

TEST(ExternalThree, VrmlLoaderReadsOurOutputWithTheSameTriangleCounts) {
    const fs::path node_dir = MESHPOST_NODE_TOOLS_DIR;
    ASSERT_TRUE(fs::exists(node_dir / "node_modules/three"))
        << "npm `three` missing: run tools/setup.sh (installs it into tools/checks/node)";
    const fs::path dir =
        fs::temp_directory_path() / ("meshpost_three_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string inputs[] = {"fixtures/examples/knot.obj", "fixtures/wrl/tetra.wrl",
                                  "fixtures/wrl/ccw_false.wrl", "fixtures/wrl/def_use.wrl",
                                  "fixtures/wrl/concave.wrl",   "fixtures/x3d/triangle_sets.x3d"};
    for (const std::string& in : inputs) {
        SCOPED_TRACE(in);
        auto d = read_scene(fs::path(MESHPOST_SOURCE_DIR) / in);
        ASSERT_TRUE(d) << d.error().to_string();
        RefineOptions o;
        o.levels = 1;
        auto r = refine(d->scene, o);
        ASSERT_TRUE(r) << r.error().to_string();
        const fs::path out = dir / (fs::path(in).stem().string() + ".wrl");
        auto w = write_scene(r->scene, out);
        ASSERT_TRUE(w) << w.error().to_string();
        // Expected: triangles summed over shape instances (three.js expands USE).
        auto back = read_scene(out);
        ASSERT_TRUE(back);
        const auto parsed = test::run_node("three-parse.mjs", test::quote(out));
        const std::string& text = parsed.out;
        ASSERT_EQ(parsed.exit_code(), 0) << text;
        const auto j = nlohmann::json::parse(text);
        // Count each shape once per path from a root (three.js expands USE).
        const Scene& sc = back->scene;
        std::function<std::size_t(std::uint32_t, int)> count = [&](std::uint32_t n,
                                                                   int depth) -> std::size_t {
            if (depth > 64) return 0;
            std::size_t t = 0;
            for (const std::uint32_t s : sc.nodes[n].shapes)
                if (sc.shapes[s].mode == PrimitiveMode::Triangles)
                    t += sc.shapes[s].mesh.face_count();
            for (const std::uint32_t c : sc.nodes[n].children) t += count(c, depth + 1);
            return t;
        };
        std::size_t instanced = 0;
        for (const std::uint32_t root : sc.roots) instanced += count(root, 0);
        EXPECT_EQ(j["triangles"].get<std::size_t>(), instanced) << text;
    }
    fs::remove_all(dir);
}
