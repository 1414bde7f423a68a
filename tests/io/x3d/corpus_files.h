// SPDX-License-Identifier: Apache-2.0
// The real VRML97 / X3D files of ../shared/models that the corpus suites run over
// (corpus_test.cpp, def_names_test.cpp): vrml-x3d-corpus, castle-engine-demo-models and
// assimp's WRL, relative to kCorpusRoot; one "" entry (a test that skips) without them.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace x3dcorpus {

namespace fs = std::filesystem;

inline const fs::path kCorpusRoot = fs::path(MESHPOST_SHARED_MODELS_DIR);

/// Files that are not well-formed (see the corpus MANIFEST); they must fail cleanly.
inline bool is_broken(const std::string& rel) {
    // double_def.wrl is legal VRML97 (the later DEF wins), so it is read.
    if (rel.find("double_def.wrl") != std::string::npos) return false;
    return rel.find("/broken/") != std::string::npos ||
           rel.find("ElevationGrid_Large.x3db") != std::string::npos;
}

/// Well-formed files meshpost still does not handle, each with the reason; the list
/// only shrinks (a file that starts to pass is reported so that it is removed here).
/// (Empty since Castle's Appearance.effects, water_final_using_noise_from_shaders.x3dv, is
/// skipped with a loss.)
inline const std::vector<std::pair<std::string, std::string>> kKnownFailures = {};

inline std::string known_failure(const std::string& rel) {
    for (const auto& [name, why] : kKnownFailures)
        if (rel.ends_with(name)) return why;
    return {};
}

inline bool has_suffix(std::string n, const char* s) {
    std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
    const std::string t(s);
    return n.size() >= t.size() && n.compare(n.size() - t.size(), t.size(), t) == 0;
}

inline std::vector<std::string> corpus_files() {
    std::vector<std::string> out;
    std::error_code ec;
    for (const char* dir :
         {"vrml-x3d-corpus", "castle-engine-demo-models", "assimp-testmodels/WRL"}) {
        if (!fs::is_directory(kCorpusRoot / dir, ec)) continue;
        for (auto it = fs::recursive_directory_iterator(kCorpusRoot / dir, ec);
             it != fs::recursive_directory_iterator(); it.increment(ec)) {
            if (!it->is_regular_file()) continue;
            const std::string n = it->path().filename().string();
            for (const char* e : {".wrl", ".wrz", ".wrl.gz", ".x3d", ".x3d.gz", ".x3dz", ".x3dv",
                                  ".x3dv.gz", ".x3dvz", ".x3db"})
                if (has_suffix(n, e)) {
                    out.push_back(fs::relative(it->path(), kCorpusRoot).string());
                    break;
                }
        }
    }
    std::sort(out.begin(), out.end());
    if (out.empty()) out.push_back("");  // one test that skips
    return out;
}

inline std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
    std::string n = info.param.empty() ? std::string("absent") : info.param;
    for (char& c : n)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return n;
}

}  // namespace x3dcorpus
