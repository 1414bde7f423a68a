// SPDX-License-Identifier: Apache-2.0
// The bad-input catalogue as data (issue #8, ROBUSTNESS.md): every file in
// fixtures/bad/ has a row in fixtures/bad/CATALOGUE.tsv saying which class it is
// and what meshpost must do with it. Each row is checked twice:
// - through the library: the error code, the message and where it points (line,
//   byte offset or the file with a JSON pointer in the message) of the read, the
//   refinement or the glTF write (stage read | refine | write); or a successful
//   read (and refinement) with the diagnostic the row names, or faces=N;
// - through the command line: the exit code of that error, and no output file and
//   no temporary file left behind; a warning row also fails under --strict, again
//   without an output file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "io_helpers.h"
#include "meshpost/meshpost.h"

namespace meshpost::test {
namespace {

const fs::path kBad = fs::path(MESHPOST_FIXTURES_DIR) / "bad";

struct Row {
    std::string klass, file, stage, expect, where, text;
    int line = 0;  // in CATALOGUE.tsv
};

// GoogleTest finds the printer by this name.
void PrintTo(const Row& r, std::ostream* os) {  // NOLINT(readability-identifier-naming)
    *os << "CATALOGUE.tsv:" << r.line << " " << r.klass << " " << r.file;
}

std::vector<Row> load_rows() {
    std::vector<Row> rows;
    std::ifstream in(kBad / "CATALOGUE.tsv");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, '\t');) f.push_back(cell);
        Row r;
        r.line = n;
        if (f.size() >= 5) {
            r.klass = f[0];
            r.file = f[1];
            r.stage = f[2];
            r.expect = f[3];
            r.where = f[4];
            r.text = f.size() > 5 ? f[5] : "";
        }
        rows.push_back(r);
    }
    return rows;
}

ErrorCode code_named(const std::string& s) {
    if (s == "PARSE") return ErrorCode::Parse;
    if (s == "UNSUPPORTED") return ErrorCode::Unsupported;
    if (s == "LIMIT") return ErrorCode::LimitExceeded;
    if (s == "INVALID_MESH") return ErrorCode::InvalidMesh;
    if (s == "IO") return ErrorCode::Io;
    ADD_FAILURE() << "unknown error code " << s;
    return ErrorCode::Internal;
}

int exit_code_of(ErrorCode c) {  // README's table
    switch (c) {
        case ErrorCode::Parse:
        case ErrorCode::InvalidMesh:
        case ErrorCode::Io:
            return 1;
        case ErrorCode::Unsupported:
            return 3;
        case ErrorCode::LimitExceeded:
            return 5;
        default:
            return 70;
    }
}

Diagnostic::Kind kind_named(const std::string& s) {
    if (s == "warning") return Diagnostic::Kind::Warning;
    if (s == "loss") return Diagnostic::Kind::Loss;
    if (s == "repair") return Diagnostic::Kind::Repair;
    return Diagnostic::Kind::Note;
}

struct CliRun {
    int code = -1;
    std::string err;
};

// The CLI with argv (no shell), stderr captured, stdout dropped.
CliRun run_cli(const std::vector<std::string>& args) {
    const fs::path err = fs::temp_directory_path() / ("meshpost_cat_" + std::to_string(::getpid()));
    const pid_t pid = ::fork();
    if (pid == 0) {
        std::vector<char*> argv{const_cast<char*>(MESHPOST_CLI)};
        for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        if (!std::freopen(err.c_str(), "w", stderr) || !std::freopen("/dev/null", "w", stdout))
            ::_exit(99);
        ::execv(MESHPOST_CLI, argv.data());
        ::_exit(98);
    }
    int st = 0;
    ::waitpid(pid, &st, 0);
    CliRun r;
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    const std::ifstream e(err);
    std::stringstream s;
    s << e.rdbuf();
    r.err = s.str();
    fs::remove(err);
    return r;
}

bool dir_is_empty(const fs::path& d) { return fs::is_empty(d); }

class Catalogue : public ::testing::TestWithParam<Row> {};

TEST_P(Catalogue, RowHolds) {
    const Row& row = GetParam();
    SCOPED_TRACE("CATALOGUE.tsv:" + std::to_string(row.line) + " " + row.klass + " " + row.file);
    ASSERT_FALSE(row.klass.empty()) << "a row needs class, file, stage, expect, where[, text]";
    const fs::path file = kBad / row.file;
    ASSERT_TRUE(fs::exists(file)) << file;
    const bool is_error = row.expect.rfind("error:", 0) == 0;

    // The library.
    auto read = read_scene(file);
    if (is_error && row.stage == "write") {
        // Reads; writing it as glTF is what fails (the CLI below writes .glb too).
        ASSERT_TRUE(read.has_value()) << read.error().to_string();
        const TempDir dir;
        auto w = write_scene(read->scene, dir.path / "out.glb");
        ASSERT_FALSE(w.has_value()) << "wrote, expected " << row.expect;
        EXPECT_EQ(w.error().code, code_named(row.expect.substr(6))) << w.error().to_string();
        EXPECT_NE(w.error().message.find(row.text), std::string::npos) << w.error().to_string();
        EXPECT_TRUE(dir_is_empty(dir.path));
    } else if (is_error && row.stage == "read") {
        ASSERT_FALSE(read.has_value()) << "read, expected " << row.expect;
        const Error& e = read.error();
        EXPECT_EQ(e.code, code_named(row.expect.substr(6))) << e.to_string();
        EXPECT_NE(e.message.find(row.text), std::string::npos) << e.to_string();
        EXPECT_NE(e.where.file.find(row.file), std::string::npos) << e.to_string();
        if (row.where == "line") {
            EXPECT_GT(e.where.line, 0u) << e.to_string();
        } else if (row.where == "byte") {
            EXPECT_TRUE(e.where.has_byte_offset) << e.to_string();
        } else if (row.where == "pointer") {
            EXPECT_NE(e.message.find('/'), std::string::npos) << e.to_string();
        }
    } else {
        ASSERT_TRUE(read.has_value()) << read.error().to_string();
        Diagnostics all = read->diagnostics;
        if (row.stage == "refine") {
            RefineOptions ro;
            ro.levels = 1;
            for (const bool uniform : {true, false}) {
                ro.uniform = uniform;
                auto refined = refine(read->scene, ro);
                if (is_error) {
                    ASSERT_FALSE(refined.has_value());
                    EXPECT_EQ(refined.error().code, code_named(row.expect.substr(6)));
                    EXPECT_NE(refined.error().message.find(row.text), std::string::npos)
                        << refined.error().to_string();
                    continue;
                }
                ASSERT_TRUE(refined.has_value()) << refined.error().to_string();
                for (const ShapeRefineReport& s : refined->shapes)
                    all.insert(all.end(), s.stats.diagnostics.begin(), s.stats.diagnostics.end());
                // Whatever the input, old vertices stay and every coordinate is finite.
                for (std::size_t i = 0; i < read->scene.shapes.size(); ++i) {
                    const Mesh& in = read->scene.shapes[i].mesh;
                    const Mesh& out = refined->scene.shapes[i].mesh;
                    ASSERT_GE(out.vertex_count(), in.vertex_count());
                    EXPECT_EQ(0, std::memcmp(in.positions.data(), out.positions.data(),
                                             in.positions.size() * sizeof in.positions[0]));
                    for (const Vec3f& c : out.positions)
                        ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z));
                }
            }
        }
        if (row.text.rfind("faces=", 0) == 0) {
            std::size_t faces = 0;
            for (const Shape& sh : read->scene.shapes) faces += sh.mesh.face_count();
            EXPECT_EQ(std::to_string(faces), row.text.substr(6));
        } else if (row.expect != "ok" || !row.text.empty()) {
            const Diagnostic::Kind want = kind_named(row.expect);
            bool found = false;
            for (const Diagnostic& d : all)
                found = found || ((row.expect == "ok" || d.kind == want) &&
                                  d.message.find(row.text) != std::string::npos);
            std::string said;
            for (const Diagnostic& d : all) said += "\n  " + d.to_string();
            EXPECT_TRUE(found) << "no " << row.expect << " containing '" << row.text
                               << "'; said:" << said;
        }
    }

    // The command line: exit code, and nothing written on failure.
    const TempDir out_dir;
    const fs::path out = out_dir.path / "out.glb";
    const CliRun r = run_cli({"refine", file.string(), "-o", out.string(), "-l", "1", "-q"});
    if (is_error) {
        // A write error names the output file, a read error the input.
        if (row.stage == "write") {
            EXPECT_NE(r.err.find("out.glb"), std::string::npos) << r.err;
        }
        EXPECT_EQ(r.code, exit_code_of(code_named(row.expect.substr(6)))) << r.err;
        if (row.stage != "write") {
            EXPECT_NE(r.err.find(row.file), std::string::npos) << r.err;
        }
        EXPECT_TRUE(dir_is_empty(out_dir.path)) << "output or temporary file left";
    } else {
        EXPECT_EQ(r.code, 0) << r.err;
        EXPECT_TRUE(fs::exists(out));
        if (row.expect == "warning" || row.expect == "repair" || row.expect == "loss") {
            fs::remove(out);
            const CliRun s =
                run_cli({"refine", file.string(), "-o", out.string(), "-l", "1", "-q", "--strict"});
            EXPECT_NE(s.code, 0) << "--strict must fail on a " << row.expect;
            EXPECT_NE(s.err.find("--strict"), std::string::npos) << s.err;
            EXPECT_TRUE(dir_is_empty(out_dir.path)) << "--strict left a file";
        }
    }
}

std::string row_name(const ::testing::TestParamInfo<Row>& info) {
    std::string n = info.param.klass + "_" + info.param.file;
    for (char& c : n)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return n;
}

INSTANTIATE_TEST_SUITE_P(Fixtures, Catalogue, ::testing::ValuesIn(load_rows()), row_name);

// Every file in fixtures/bad/ is in the table, and the table names no file twice.
TEST(CatalogueTable, CoversEveryBadFixture) {
    std::set<std::string> listed;
    for (const Row& r : load_rows()) EXPECT_TRUE(listed.insert(r.file).second) << r.file;
    std::size_t files = 0;
    for (const auto& e : fs::directory_iterator(kBad)) {
        const std::string name = e.path().filename().string();
        if (name == "CATALOGUE.tsv" || name == "README.md") continue;
        ++files;
        EXPECT_TRUE(listed.count(name)) << name << " has no row in CATALOGUE.tsv";
    }
    EXPECT_GE(files, 25u);
}

// T8: repeated positions under different indices are not welded (no silent
// weld): the two triangles of t8_duplicate_vertices.off stay two sheets, each
// refined on its own, so every edge of both is a boundary.
TEST(CatalogueT8, DuplicateVerticesAreNotWelded) {
    auto r = read_scene(kBad / "t8_duplicate_vertices.off");
    ASSERT_TRUE(r.has_value()) << r.error().to_string();
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_EQ(r->scene.shapes[0].mesh.vertex_count(), 6u);
    RefineOptions o;
    o.levels = 1;
    o.uniform = true;
    auto refined = refine(r->scene, o);
    ASSERT_TRUE(refined.has_value()) << refined.error().to_string();
    const LevelStats& level = refined->shapes[0].stats.levels.at(0);
    EXPECT_EQ(level.edges, 6u);
    EXPECT_EQ(level.boundary_edges, 6u) << "the shared diagonal was welded";
    EXPECT_EQ(refined->scene.shapes[0].mesh.vertex_count(), 12u);  // 6 + 3 per sheet
}

// N7: zero-length input normals never come out as NaN; refined normals are unit.
TEST(CatalogueN7, ZeroLengthNormalsGiveUnitNormals) {
    auto r = read_scene(kBad / "n7_zero_normals.wrl");
    ASSERT_TRUE(r.has_value()) << r.error().to_string();
    auto refined = refine(r->scene, RefineOptions{});
    ASSERT_TRUE(refined.has_value()) << refined.error().to_string();
    const AttributeChannel* n = refined->scene.shapes.at(0).mesh.find(AttributeKind::Normal);
    ASSERT_NE(n, nullptr) << "the normals were dropped";
    ASSERT_FALSE(n->values.empty());
    for (std::size_t i = 0; i + 2 < n->values.size(); i += 3) {
        const double x = n->values[i], y = n->values[i + 1], z = n->values[i + 2];
        ASSERT_TRUE(std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) << "normal " << i / 3;
        EXPECT_NEAR(std::sqrt(x * x + y * y + z * z), 1.0, 1e-5) << "normal " << i / 3;
    }
}

// V4: an over-long token is a limit error at its line and column, found without
// reading it whole (generated at test time: 70 kB and 20 MB identifiers).
TEST(CatalogueV4, OverLongTokenIsALimitErrorAtItsPlace) {
    for (const std::size_t length : {std::size_t{70'000}, std::size_t{20'000'000}}) {
        const std::string doc = "#VRML V2.0 utf8\nTransform {\n  children DEF " +
                                std::string(length, 'A') + " Group {} }\n";
        const std::vector<std::uint8_t> bytes(doc.begin(), doc.end());
        auto r = read_scene(bytes, "long.wrl");
        ASSERT_FALSE(r.has_value()) << length;
        EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded) << r.error().to_string();
        EXPECT_EQ(r.error().where.line, 3u) << r.error().to_string();
        EXPECT_EQ(r.error().where.column, 16u) << r.error().to_string();
        EXPECT_NE(r.error().message.find("longer than"), std::string::npos)
            << r.error().to_string();
    }
}

// X4: a 12 MB coordIndex attribute (past the 10 MB some XML parsers stop at) is
// read, its numbers parsed in place; what bounds it is --max-input-bytes and
// --max-faces, each an error before the mesh is built.
TEST(CatalogueX4, HugeAttributeIsReadAndBoundedByTheLimits) {
    std::string doc =
        "<?xml version=\"1.0\"?>\n<X3D version=\"3.3\"><Scene><Shape><IndexedFaceSet "
        "coordIndex=\"";
    const std::size_t faces = 12u << 20 >> 4;  // 16 bytes a face
    doc.reserve(faces * 16 + 256);
    for (std::size_t f = 0; f < faces; ++f)
        doc += (f % 2 ? "0 2 3 -1        " : "0 1 2 -1        ");
    doc +=
        "\"><Coordinate point=\"0 0 0 1 0 0 1 1 0 0 1 "
        "0\"/></IndexedFaceSet></Shape></Scene></X3D>\n";
    ASSERT_GT(doc.size(), 12u << 20);
    const std::vector<std::uint8_t> bytes(doc.begin(), doc.end());
    ReadOptions ro;
    ro.format = Format::X3d;
    auto r = read_scene(bytes, "huge.x3d", ro);
    ASSERT_TRUE(r.has_value()) << r.error().to_string();
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_EQ(r->scene.shapes[0].mesh.face_count(), faces);

    ro.limits.max_input_bytes = 1u << 20;
    auto small = read_scene(bytes, "huge.x3d", ro);
    ASSERT_FALSE(small.has_value());
    EXPECT_EQ(small.error().code, ErrorCode::LimitExceeded) << small.error().to_string();

    ro.limits = Limits{};
    ro.limits.max_faces = 1000;
    auto few = read_scene(bytes, "huge.x3d", ro);
    ASSERT_FALSE(few.has_value());
    EXPECT_EQ(few.error().code, ErrorCode::LimitExceeded) << few.error().to_string();
    EXPECT_NE(few.error().to_string().find("huge.x3d"), std::string::npos);
}

// X6: the declared ISO-8859-1 title arrives as UTF-8; the UTF-16 copy of
// x11_duplicate_def.x3d reads as the same scene.
TEST(CatalogueX6, DeclaredEncodingsAreConvertedToUtf8) {
    auto latin1 = read_scene(kBad / "x6_latin1.x3d");
    ASSERT_TRUE(latin1.has_value()) << latin1.error().to_string();
    EXPECT_EQ(latin1->scene.header_comment, "caf\xC3\xA9");
    auto utf16 = read_scene(kBad / "x6_utf16le.x3d");
    auto utf8 = read_scene(kBad / "x11_duplicate_def.x3d");
    ASSERT_TRUE(utf16.has_value()) << utf16.error().to_string();
    ASSERT_TRUE(utf8.has_value()) << utf8.error().to_string();
    ASSERT_EQ(utf16->scene.shapes.size(), 3u);
    ASSERT_EQ(utf16->scene.shapes.size(), utf8->scene.shapes.size());
    for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(utf16->scene.shapes[i].mesh.positions, utf8->scene.shapes[i].mesh.positions);
        EXPECT_EQ(utf16->scene.shapes[i].material, utf8->scene.shapes[i].material);
    }
}

// X11: after the second DEF, USE refers to the new node (VRML97 4.6.2; X3D 4.4.3).
TEST(CatalogueX11, LaterDefShadowsTheEarlierOne) {
    auto x3d = read_scene(kBad / "x11_duplicate_def.x3d");
    ASSERT_TRUE(x3d.has_value()) << x3d.error().to_string();
    const Scene& s = x3d->scene;
    ASSERT_EQ(s.shapes.size(), 3u);
    ASSERT_GE(s.shapes[1].material, 0);
    EXPECT_EQ(s.shapes[2].material, s.shapes[1].material);  // the blue one
    EXPECT_NE(s.shapes[2].material, s.shapes[0].material);

    auto wrl = read_scene(kBad / "x11_duplicate_def.wrl");
    ASSERT_TRUE(wrl.has_value()) << wrl.error().to_string();
    bool found = false;
    for (const Node& n : wrl->scene.nodes)
        for (const std::uint32_t c : n.children)
            if (wrl->scene.nodes[c].name == "A") {
                EXPECT_EQ(wrl->scene.nodes[c].transform.translation[1], 2.0);
                found = true;
            }
    EXPECT_TRUE(found) << "the USE of A is not a child of the last Transform";
}

}  // namespace
}  // namespace meshpost::test
