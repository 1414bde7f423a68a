// SPDX-License-Identifier: Apache-2.0
// Golden outputs: every small fixture of our own (fixtures/wrl, fixtures/x3d,
// fixtures/examples) converted into every output format, and refined with the default
// options and with plain uniform MBS, compared byte for byte with fixtures/golden/.
// A change that moves any output byte must say why in its commit; refresh on purpose
// with `meshpost_tests --update-golden --gtest_filter='Golden.*'` (as draco's
// --update_golden_files; MESHPOST_UPDATE_GOLDEN=1 does the same), then review the diff.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "helpers.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

const fs::path kFixtures = MESHPOST_FIXTURES_DIR;
const fs::path kGolden = kFixtures / "golden";

const std::vector<const char*> kAllFormats{"wrl", "x3dv", "x3d", "gltf", "glb",
                                           "obj", "ply",  "off", "stl",  "drc"};

/// Which inputs a mode runs on.
enum class Inputs {
    Small,      // fixtures/wrl and fixtures/x3d
    WithLarge,  // also fixtures/examples (larger meshes)
    Reread,     // two fixtures as the convert mode wrote them in every format: each reader
};

struct Mode {
    const char* name;     // folder under fixtures/golden
    const char* command;  // convert or refine, with its options
    std::vector<const char*> formats;
    Inputs inputs;
};

const std::vector<Mode>& modes() {
    static const std::vector<Mode> m{
        {"convert", "convert", kAllFormats, Inputs::WithLarge},
        {"refine-default", "refine", kAllFormats, Inputs::Small},
        {"refine-uniform-mbs", "refine --uniform --no-tension -l 1", kAllFormats,
         Inputs::WithLarge},
        // Every reader, through the default refine, into the two richest writers.
        {"reread-refine-default", "refine", {"glb", "wrl"}, Inputs::Reread},
    };
    return m;
}

std::vector<fs::path> inputs(Inputs which) {
    std::vector<fs::path> out;
    if (which == Inputs::Reread) {
        // convert's outputs of these two, one per format (a .gltf with its .bin beside it).
        for (const char* base : {"wrl-all_fields.wrl", "wrl-tetra.wrl"})
            for (const char* ext : kAllFormats)
                out.push_back(kGolden / "convert" / (std::string(base) + "." + ext) /
                              ("out." + std::string(ext)));
        return out;
    }
    std::vector<std::string> dirs{"wrl", "x3d"};
    if (which == Inputs::WithLarge) dirs.push_back("examples");
    for (const auto& d : dirs)
        for (const auto& e : fs::directory_iterator(kFixtures / d))
            if (e.is_regular_file()) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

/// The golden name of an input: its folder and file name, e.g. wrl-tetra.wrl (for a
/// reread input, the golden folder it comes from, e.g. wrl-tetra.wrl.drc).
std::string case_name(const fs::path& in) {
    if (in.filename().string().rfind("out.", 0) == 0) return in.parent_path().filename().string();
    return in.parent_path().filename().string() + "-" + in.filename().string();
}

std::vector<fs::path> files_in(const fs::path& dir) {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file()) out.push_back(e.path().filename());
    std::sort(out.begin(), out.end());
    return out;
}

/// Runs one mode over its inputs and compares (or, with --update-golden, rewrites) its
/// golden files; returns how many files were the same to the byte.
std::size_t check_mode(const Mode& mode) {
    const bool update = update_golden_requested();
    std::size_t compared = 0;
    for (const fs::path& in : inputs(mode.inputs)) {
        // A reread input that convert refused (its golden folder holds "error") is absent.
        if (!fs::exists(in)) continue;
        for (const char* ext : mode.formats) {
            // Each output in its own folder, so the .gltf's .bin has a fixed name.
            const std::string name = case_name(in) + "." + ext;
            const fs::path golden = kGolden / mode.name / name;
            const TempDir dir;
            const fs::path out = dir.path / ("out." + std::string(ext));
            const auto r = run(std::string(MESHPOST_CLI) + " " + mode.command + " " + quote(in) +
                               " -o " + quote(out) + " -q 2>&1");
            if (r.status != 0) {
                // A combination the tool refuses (a loss under a format) is golden too:
                // the refusal is recorded as the one file "error".
                EXPECT_NE(r.out.find("error["), std::string::npos) << name << ": " << r.out;
                if (r.out.find("error[") == std::string::npos) continue;
                fs::remove_all(dir.path);
                fs::create_directories(dir.path);
                write_bytes(dir.path / "error", as_bytes(r.out.substr(r.out.find("error["))));
            }
            if (update) {
                fs::remove_all(golden);
                fs::create_directories(golden);
                for (const auto& f : files_in(dir.path)) fs::copy_file(dir.path / f, golden / f);
                continue;
            }
            if (!fs::is_directory(golden)) {
                ADD_FAILURE() << golden << " is missing: run meshpost_tests --update-golden "
                              << "--gtest_filter='Golden.*' to create it";
                continue;
            }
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
    return compared;
}

const Mode& mode_named(const char* name) {
    for (const Mode& m : modes())
        if (std::string(m.name) == name) return m;
    throw std::logic_error(name);
}

// One test per mode, in the order --update-golden needs (reread reads convert's outputs).
TEST(Golden, ConvertIsByteIdentical) {
    const std::size_t n = check_mode(mode_named("convert"));
    if (!update_golden_requested()) {
        EXPECT_GT(n, 100u) << "too few golden files compared";
    }
}

TEST(Golden, DefaultRefineIsByteIdentical) {
    const std::size_t n = check_mode(mode_named("refine-default"));
    if (!update_golden_requested()) {
        EXPECT_GT(n, 100u) << "too few golden files compared";
    }
}

TEST(Golden, UniformMbsIsByteIdentical) {
    const std::size_t n = check_mode(mode_named("refine-uniform-mbs"));
    if (!update_golden_requested()) {
        EXPECT_GT(n, 100u) << "too few golden files compared";
    }
}

TEST(Golden, EveryReaderThroughRefineIsByteIdentical) {
    const std::size_t n = check_mode(mode_named("reread-refine-default"));
    if (!update_golden_requested()) {
        EXPECT_GT(n, 30u) << "too few golden files compared";
    }
}

}  // namespace
}  // namespace meshpost::test
