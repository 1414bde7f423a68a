// SPDX-License-Identifier: Apache-2.0
// Across formats: VRML/X3D scenes refined to glTF pass the Khronos validator, and
// glTF scenes refined to VRML/X3D are read by tovrmlx3d without a warning.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "io/x3d/vrml_test_helpers.h"
#include "io_helpers.h"
#include "meshpost/io.h"
#include "meshpost/refine.h"

namespace fs = std::filesystem;
using namespace meshpost;

namespace {

fs::path scratch() {
    const fs::path d = fs::temp_directory_path() / ("meshpost_cross_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
}

Scene refined(const fs::path& in) {
    auto d = read_scene(in);
    EXPECT_TRUE(d) << d.error().to_string();
    if (!d) return {};
    RefineOptions o;
    o.levels = 1;
    auto r = refine(d->scene, o);
    EXPECT_TRUE(r) << r.error().to_string();
    return r ? r->scene : Scene{};
}

}  // namespace

TEST(CrossFormat, VrmlAndX3dScenesBecomeValidGltf) {
    const fs::path node_dir = MESHPOST_NODE_TOOLS_DIR;
    ASSERT_TRUE(fs::exists(node_dir / "node_modules/gltf-validator")) << "run tools/setup.sh";
    const fs::path dir = scratch();
    int n = 0;
    for (const char* sub : {"fixtures/wrl", "fixtures/x3d"}) {
        for (const auto& e : fs::directory_iterator(fs::path(MESHPOST_SOURCE_DIR) / sub)) {
            SCOPED_TRACE(e.path().string());
            const Scene s = refined(e.path());
            for (const bool draco : {false, true}) {
                WriteOptions w;
                w.draco = draco;
                const fs::path out =
                    dir / (e.path().stem().string() + (draco ? "-draco" : "") + ".glb");
                auto wr = write_scene(s, out, w);
                ASSERT_TRUE(wr) << wr.error().to_string();
                const auto r = test::run_node("validate-gltf.mjs", test::quote(out) + " 2>&1");
                EXPECT_EQ(r.exit_code(), 0) << r.out;
                EXPECT_NE(r.out.find("\"errors\":0"), std::string::npos) << r.out;
                ++n;
            }
        }
    }
    EXPECT_GT(n, 4);
    fs::remove_all(dir);
}

TEST(CrossFormat, GltfScenesBecomeVrmlAndX3dThatTovrmlx3dReads) {
    if (std::system("command -v tovrmlx3d >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "tovrmlx3d not installed (Debian view3dscene; tools/setup.sh installs it)";
    const fs::path models = MESHPOST_SHARED_MODELS_DIR;
    if (!fs::exists(models)) GTEST_SKIP() << "../shared/models is absent";
    const fs::path dir = scratch();
    for (const char* rel : {"glTF-Sample-Assets/Box/glTF-Draco/Box.gltf",
                            "glTF-Sample-Assets/Duck/glTF-Draco/Duck.gltf",
                            "glTF-Sample-Assets/CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf",
                            "draco-testdata/Box_Draco.glb"}) {
        SCOPED_TRACE(rel);
        const Scene s = refined(models / rel);
        ASSERT_FALSE(s.shapes.empty());
        for (const char* ext : {".wrl", ".x3d", ".x3dv"}) {
            const fs::path out = dir / (fs::path(rel).stem().string() + ext);
            auto wr = write_scene(s, out);
            ASSERT_TRUE(wr) << wr.error().to_string();
            const std::string text = vrmltest::tovrmlx3d_stderr(out);
            EXPECT_EQ(text.find("Warning"), std::string::npos) << out << ":\n" << text;
            // And we read back what we wrote, with the same face count.
            auto back = read_scene(out);
            ASSERT_TRUE(back) << back.error().to_string();
            EXPECT_EQ(back->scene.face_count(), s.face_count());
        }
    }
    fs::remove_all(dir);
}
