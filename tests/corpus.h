// SPDX-License-Identifier: Apache-2.0
// The inputs the writer tests compare on: the repository's fixtures and, when they
// are present, the shared models (../shared/models) of the mesh and scene formats.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "io_helpers.h"

namespace meshpost::test {

/// Every fixture in wrl/, x3d/ and examples/, and every file of a mesh or scene
/// format under 8 MiB in the shared model folders that exist.
inline std::vector<fs::path> writer_corpus() {
    std::vector<fs::path> out;
    const fs::path fixtures = MESHPOST_FIXTURES_DIR;
    for (const char* dir : {"wrl", "x3d", "examples"})
        for (const auto& e : fs::directory_iterator(fixtures / dir))
            if (e.is_regular_file()) out.push_back(e.path());
    for (const char* dir : {"common-3d-test-models", "libigl-tutorial-data", "draco-encoded",
                            "draco-testdata", "glTF-Sample-Assets", "vrml-x3d-corpus"}) {
        if (!fs::exists(kModels / dir)) continue;
        for (const auto& e : fs::recursive_directory_iterator(kModels / dir)) {
            const std::string ext = e.path().extension().string();
            if (e.is_regular_file() && e.file_size() < (8u << 20) &&
                (ext == ".obj" || ext == ".off" || ext == ".ply" || ext == ".stl" ||
                 ext == ".drc" || ext == ".glb" || ext == ".gltf" || ext == ".wrl" ||
                 ext == ".x3d" || ext == ".x3dv"))
                out.push_back(e.path());
        }
    }
    return out;
}

/// Encodes `scene` as `format` and expects exactly the bytes of `oracle` (the old
/// Draco encoder path), or a refusal where the oracle is empty (it refused too).
inline void expect_oracle_bytes(const std::vector<std::uint8_t>& oracle, const Scene& scene,
                                Format format, const std::string& what, std::size_t& compared) {
    WriteOptions wo;
    wo.format = format;
    Diagnostics diags;
    auto ours = encode_scene(scene, wo, diags);
    if (oracle.empty()) {  // the old path refused it: so must the new one
        EXPECT_FALSE(ours && !ours->empty()) << what;
        return;
    }
    ASSERT_TRUE(ours) << what << ": " << ours.error().to_string();
    EXPECT_TRUE(*ours == oracle) << what << ": " << ours->size() << " bytes against "
                                 << oracle.size();
    ++compared;
}

/// Writer tests after refinement: each input that exists, read and refined one level
/// with the default options, given to check(refined scene, name). The inputs: knot.obj,
/// all_fields.wrl, then spot.obj, fandisk.off and `more` from the shared models.
template <class Check>
void for_each_refined(const Check& check, const std::vector<fs::path>& more = {}) {
    const fs::path fixtures = MESHPOST_FIXTURES_DIR;
    std::vector<fs::path> inputs = {fixtures / "examples" / "knot.obj",
                                    fixtures / "wrl" / "all_fields.wrl",
                                    kModels / "common-3d-test-models" / "spot.obj",
                                    kModels / "libigl-tutorial-data" / "fandisk.off"};
    inputs.insert(inputs.end(), more.begin(), more.end());
    for (const fs::path& in : inputs) {
        if (!fs::exists(in)) continue;
        auto decoded = read_scene(in);
        ASSERT_TRUE(decoded) << in;
        RefineOptions ro;
        ro.levels = 1;
        auto refined = refine(decoded->scene, ro, 1);
        ASSERT_TRUE(refined) << in;
        check(refined->scene, in.string() + " refined");
    }
}

}  // namespace meshpost::test
