// SPDX-License-Identifier: Apache-2.0
// The real VRML97 / X3D files of ../shared/models (vrml-x3d-corpus, castle-engine-demo-models,
// assimp WRL), one test each: `meshpost refine` with its defaults exits 0 on every
// well-formed file, fails with a located error and no output on a broken one, and
// tovrmlx3d (Debian view3dscene) re-reads the output with no warning that the input itself
// does not raise. tools/checks/x3d_corpus.py prints the same as a table (docs/vrml.md).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io/x3d/corpus_files.h"
#include "io_helpers.h"

namespace {

namespace fs = std::filesystem;
using meshpost::test::quote;
using meshpost::test::run;
using meshpost::test::TempDir;
using x3dcorpus::corpus_files;
using x3dcorpus::has_suffix;
using x3dcorpus::is_broken;
using x3dcorpus::kCorpusRoot;
using x3dcorpus::known_failure;
using x3dcorpus::test_name;

/// tovrmlx3d warnings on an output that are known and not meshpost's doing, each with the
/// reason: {file name, part of the warning, why}. Like kKnownFailures, this only shrinks.
struct KnownWarning {
    const char* file;
    const char* text;
    const char* why;
};
const std::vector<KnownWarning> kKnownWarnings = {
    {"FoldingTrailer.x3dv", "Expected boolean constant",
     "X3D 3.1 CADLayer.visible is MFBool, tovrmlx3d reads the later SFBool; it never reaches "
     "that line of the input, whose #/* */# block comment it stops at"},
    {"externproto3.wrl", "Cannot load external prototype",
     "the input's own EXTERNPROTO URLs are unresolvable by design (an xj3d parser test); "
     "tovrmlx3d rejects the input's header, so it only meets them in the output"},
};

bool known_warning(const std::string& rel, const std::string& warning) {
    for (const KnownWarning& k : kKnownWarnings)
        if (rel.ends_with(k.file) && warning.find(k.text) != std::string::npos) return true;
    return false;
}

/// The output name: the input's encoding, without gzip (.x3db has no writer: .x3d).
std::string output_name(const fs::path& in) {
    const std::string n = in.filename().string();
    for (const auto& [ext, out] :
         std::vector<std::pair<std::string, std::string>>{{".x3d.gz", ".x3d"},
                                                          {".x3dz", ".x3d"},
                                                          {".x3dv.gz", ".x3dv"},
                                                          {".x3dvz", ".x3dv"},
                                                          {".wrl.gz", ".wrl"},
                                                          {".wrz", ".wrl"},
                                                          {".x3db", ".x3d"}})
        if (has_suffix(n, ext.c_str())) return n.substr(0, n.size() - ext.size()) + out;
    const std::string ext = in.extension().string();
    std::string low = ext;
    std::transform(low.begin(), low.end(), low.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    return n.substr(0, n.size() - ext.size()) + low;
}

/// "line N column M" -> "line L column C" (what `line \d+ column \d+` matches). std::regex
/// is avoided: GCC 12 warns -Wmaybe-uninitialized inside <regex> under ASan.
std::string mask_positions(const std::string& s) {
    const auto digits = [&](std::size_t j) {
        while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j])) != 0) ++j;
        return j;
    };
    std::string out;
    for (std::size_t i = 0; i < s.size();) {
        if (s.compare(i, 5, "line ") == 0) {
            const std::size_t j = digits(i + 5);
            if (j > i + 5 && s.compare(j, 8, " column ") == 0) {
                const std::size_t k = digits(j + 8);
                if (k > j + 8) {
                    out += "line L column C";
                    i = k;
                    continue;
                }
            }
        }
        out += s[i++];
    }
    return out;
}

/// The last '/' in s[from, end of the run of characters other than quotes and spaces).
std::size_t last_slash_of_run(const std::string& s, std::size_t from) {
    const std::size_t run_end = std::min(s.find_first_of("\"' ", from), s.size());
    if (run_end <= from) return std::string::npos;
    const std::size_t p = s.rfind('/', run_end - 1);
    return p != std::string::npos && p >= from ? p : std::string::npos;
}

/// "file:///some/dir/name" -> "file://name".
std::string strip_file_urls(const std::string& s) {
    std::string out;
    for (std::size_t i = 0; i < s.size();) {
        if (s.compare(i, 7, "file://") == 0) {
            const std::size_t p = last_slash_of_run(s, i + 7);
            if (p != std::string::npos) {
                out += "file://";
                i = p + 1;
                continue;
            }
        }
        out += s[i++];
    }
    return out;
}

/// An absolute directory "/a/b/" not inside a word or after a dot is removed.
std::string strip_directories(const std::string& s) {
    std::string out;
    for (std::size_t i = 0; i < s.size();) {
        const bool start = i == 0 || (std::isalnum(static_cast<unsigned char>(s[i - 1])) == 0 &&
                                      s[i - 1] != '_' && s[i - 1] != '.');
        if (s[i] == '/' && start) {
            const std::size_t p = last_slash_of_run(s, i + 1);
            if (p != std::string::npos) {
                i = p + 1;
                continue;
            }
        }
        out += s[i++];
    }
    return out;
}

/// tovrmlx3d's warnings with positions and directories removed (so a moved line or the
/// temporary output directory is no new warning).
std::set<std::string> tovrmlx3d_warnings(const fs::path& file, const fs::path& scratch) {
    const fs::path err = scratch / "tovrmlx3d.stderr";
    std::set<std::string> out;
    // An open that failed with EAGAIN ("Try again") is the loaded machine's, not the
    // file's: tovrmlx3d once could not open an existing Inline under the ASan ctest
    // (CI of e7c0510, fountain_final.x3dv). Such a run is repeated, up to three times.
    for (int attempt = 0; attempt < 3; ++attempt) {
        const int rc =
            std::system(("tovrmlx3d " + quote(file) + " > /dev/null 2> " + quote(err)).c_str());
        std::ifstream in(err);
        out.clear();
        bool transient = false;
        for (std::string line; std::getline(in, line);) {
            transient = transient || line.find("Try again") != std::string::npos;
            line = strip_directories(strip_file_urls(mask_positions(line)));
            if (!line.empty()) out.insert(line);
        }
        if (rc != 0) out.insert("(exit status " + std::to_string(rc) + ")");
        if (!transient) break;
    }
    return out;
}

bool have_tovrmlx3d() { return run("command -v tovrmlx3d >/dev/null 2>&1").status == 0; }

class X3dCorpus : public ::testing::TestWithParam<std::string> {};

TEST_P(X3dCorpus, RefinesWellFormedFilesAndTovrmlx3dReadsTheOutput) {
    const std::string rel = GetParam();
    if (rel.empty())
        GTEST_SKIP() << "no VRML/X3D files under " << kCorpusRoot
                     << " (../shared/models not installed)";
    const fs::path in = kCorpusRoot / rel;
    const TempDir tmp;
    const fs::path out = tmp.path / output_name(in);
    const fs::path report = tmp.path / "report.json";
    const auto r = run(std::string(MESHPOST_CLI) + " refine " + quote(in) + " -o " + quote(out) +
                       " --report " + quote(report) + " 2> " + quote(tmp.path / "stderr"));
    const std::ifstream err_in(tmp.path / "stderr");
    std::stringstream err;
    err << err_in.rdbuf();
    const int code = WIFEXITED(r.status) ? WEXITSTATUS(r.status) : -1;
    if (is_broken(rel)) {
        EXPECT_NE(code, 0) << rel << " is malformed but was accepted";
        EXPECT_FALSE(fs::exists(out)) << rel << ": output left behind by a failed run";
        // The error names the file and a place in it (file:line:column or file: for
        // content that is not a text encoding).
        EXPECT_NE(err.str().find(in.filename().string()), std::string::npos) << err.str();
        return;
    }
    const std::string why = known_failure(rel);
    if (!why.empty()) {
        EXPECT_NE(code, 0) << rel << " now refines: remove it from kKnownFailures (" << why << ")";
        GTEST_SKIP() << "known failure: " << why << "\n" << err.str();
    }
    ASSERT_EQ(code, 0) << rel << ":\n" << err.str();
    ASSERT_TRUE(fs::exists(out));
    // Every shape meshpost read was refined (none failed or was skipped).
    std::ifstream rj(report);
    const nlohmann::json j = nlohmann::json::parse(rj);
    for (const auto& s : j["files"][0]["shapes"])
        EXPECT_TRUE(s["refined"].get<bool>()) << rel << " shape " << s["index"];
    if (!have_tovrmlx3d()) GTEST_SKIP() << "tovrmlx3d not installed (tools/setup.sh)";
    const auto before = tovrmlx3d_warnings(in, tmp.path);
    const auto after = tovrmlx3d_warnings(out, tmp.path);
    std::string fresh;
    for (const std::string& w : after)
        if (!before.count(w) && !known_warning(rel, w)) fresh += "  " + w + "\n";
    EXPECT_TRUE(fresh.empty()) << rel << ": tovrmlx3d warns on the output only:\n" << fresh;
}

INSTANTIATE_TEST_SUITE_P(Files, X3dCorpus, ::testing::ValuesIn(corpus_files()), test_name);

}  // namespace
