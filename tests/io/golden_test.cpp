// SPDX-License-Identifier: Apache-2.0
// Golden outputs: every small fixture of our own (fixtures/wrl, fixtures/x3d,
// fixtures/examples) converted into every output format, and refined with the default
// options and with plain uniform MBS, compared byte for byte with fixtures/golden/.
// A change that moves any output byte must say why in its commit; refresh on purpose
// with MESHPOST_UPDATE_GOLDEN=1 (as draco's --update_golden_files), then review the diff.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "io_helpers.h"

namespace meshpost::test {
namespace {

const fs::path kFixtures = MESHPOST_FIXTURES_DIR;
const fs::path kGolden = kFixtures / "golden";

struct Mode {
    const char* name;     // folder under fixtures/golden
    const char* command;  // convert or refine, with its options
    std::vector<const char*> formats;
    bool large_inputs;  // also run on fixtures/examples (larger meshes)
};

const std::vector<Mode>& modes() {
    static const std::vector<Mode> m{
        {"convert",
         "convert",
         {"wrl", "x3dv", "x3d", "gltf", "glb", "obj", "ply", "off", "stl", "drc"},
         true},
        {"refine-default", "refine", {"wrl", "x3dv", "x3d", "glb", "ply"}, false},
        {"refine-uniform-mbs", "refine --uniform --no-tension -l 1", {"wrl", "glb", "ply"}, true},
    };
    return m;
}

std::vector<fs::path> inputs(bool large) {
    std::vector<fs::path> out;
    std::vector<std::string> dirs{"wrl", "x3d"};
    if (large) dirs.push_back("examples");
    for (const auto& d : dirs)
        for (const auto& e : fs::directory_iterator(kFixtures / d))
            if (e.is_regular_file()) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

/// The golden name of an input: its folder and file name, e.g. wrl-tetra.wrl.
std::string case_name(const fs::path& in) {
    return in.parent_path().filename().string() + "-" + in.filename().string();
}

std::vector<fs::path> files_in(const fs::path& dir) {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file()) out.push_back(e.path().filename());
    std::sort(out.begin(), out.end());
    return out;
}

TEST(Golden, OutputsAreByteIdentical) {
    const bool update = std::getenv("MESHPOST_UPDATE_GOLDEN") != nullptr;
    std::size_t compared = 0;
    for (const Mode& mode : modes()) {
        for (const fs::path& in : inputs(mode.large_inputs)) {
            for (const char* ext : mode.formats) {
                // Each output in its own folder, so the .gltf's .bin has a fixed name.
                const std::string name = case_name(in) + "." + ext;
                const fs::path golden = kGolden / mode.name / name;
                TempDir dir;
                const fs::path out = dir.path / ("out." + std::string(ext));
                const auto r = run(std::string(MESHPOST_CLI) + " " + mode.command + " " +
                                   quote(in) + " -o " + quote(out) + " -q 2>&1");
                if (r.status != 0) {
                    // A combination the tool refuses (a loss under a format) is golden too:
                    // the refusal is recorded as the one file "error".
                    ASSERT_NE(r.out.find("error"), std::string::npos) << name << ": " << r.out;
                    fs::remove_all(dir.path);
                    fs::create_directories(dir.path);
                    write_bytes(dir.path / "error", as_bytes(r.out.substr(r.out.find("error["))));
                }
                if (update) {
                    fs::remove_all(golden);
                    fs::create_directories(golden);
                    for (const auto& f : files_in(dir.path))
                        fs::copy_file(dir.path / f, golden / f);
                    continue;
                }
                ASSERT_TRUE(fs::is_directory(golden))
                    << golden << " is missing: run with MESHPOST_UPDATE_GOLDEN=1 to create it";
                const auto got = files_in(dir.path), want = files_in(golden);
                EXPECT_EQ(got, want) << name << ": the output files differ";
                for (const auto& f : got) {
                    if (std::find(want.begin(), want.end(), f) == want.end()) continue;
                    const auto a = read_bytes(dir.path / f), b = read_bytes(golden / f);
                    if (a == b) {
                        ++compared;
                        continue;
                    }
                    std::size_t at = 0;
                    while (at < a.size() && at < b.size() && a[at] == b[at]) ++at;
                    ADD_FAILURE() << mode.name << "/" << name << "/" << f.string()
                                  << ": differs from the golden file at byte " << at << " (got "
                                  << a.size() << " bytes, golden " << b.size() << ")";
                }
            }
        }
    }
    if (!update) {
        EXPECT_GT(compared, 100u) << "too few golden files compared";
    }
}

}  // namespace
}  // namespace meshpost::test
