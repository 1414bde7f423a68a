// SPDX-License-Identifier: Apache-2.0
// io/sandbox/decode_guard: the decoded mesh comes back from the child through the
// shared memfd bit for bit (every array, attribute and the quantization grid), a
// child that crashes or runs over its budget while producing a mesh is an error in
// the parent, and the child's diagnostics come back with the mesh. (The budget and
// crash tests of run_guarded itself are in tests/io/robustness_test.cpp.)
#include "io/sandbox/decode_guard.h"

#include <gtest/gtest.h>

#include <csignal>
#include <cstring>

#include "helpers.h"
#include "mesh_equal.h"

namespace meshpost::test {
namespace {

detail::ReadContext context(const ReadOptions& ro, Diagnostics& diags) {
    return detail::ReadContext{"guarded.bin", {}, &ro, &diags};
}

Mesh sample_mesh() {
    Mesh m;
    for (int i = 0; i < 1000; ++i)
        m.positions.push_back(Vec3f{float(i) * 0.5f, -float(i) / 3.0f, 1e-30f * float(i)});
    for (std::uint32_t i = 0; i + 2 < 1000; ++i)
        m.indices.insert(m.indices.end(), {i, i + 1, i + 2});
    AttributeChannel n;
    n.name = "NORMAL";
    n.kind = AttributeKind::Normal;
    n.binding = Binding::PerCorner;
    n.components = 3;
    for (int i = 0; i < 30; ++i) n.values.push_back(float(i) / 7.0f);
    for (std::size_t i = 0; i < m.indices.size(); ++i) n.indices.push_back(std::uint32_t(i % 10));
    m.attributes.push_back(n);
    AttributeChannel c;
    c.name = "COLOR_0";
    c.kind = AttributeKind::Color;
    c.components = 4;
    c.values.assign(4000, 0.25f);
    m.attributes.push_back(c);
    m.quantization.step = 1.0 / 2047;
    m.quantization.origin[0] = -1.5;
    m.quantization.origin[1] = 2.5;
    m.quantization.origin[2] = 0.125;
    m.quantization.range = 3.0;
    m.quantization.bits = 11;
    m.quantization.has_grid = true;
    return m;
}

void expect_same(const Mesh& a, const Mesh& b) {
    expect_same_mesh(a, b);
    EXPECT_EQ(a.quantization.step, b.quantization.step);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a.quantization.origin[k], b.quantization.origin[k]);
    EXPECT_EQ(a.quantization.range, b.quantization.range);
    EXPECT_EQ(a.quantization.bits, b.quantization.bits);
    EXPECT_EQ(a.quantization.has_grid, b.quantization.has_grid);
}

TEST(DecodeGuardMesh, MeshComesBackBitForBitWithItsDiagnostics) {
    const ReadOptions ro;
    Diagnostics diags;
    const Mesh expected = sample_mesh();
    auto r = detail::run_guarded_mesh(
        [&](const detail::ReadContext& c) -> Result<Mesh> {
            c.report(Diagnostic::Kind::Repair, "merged 2 vertices", c.at_byte(12));
            return sample_mesh();
        },
        context(ro, diags), "Test");
    ASSERT_TRUE(r) << r.error().to_string();
    expect_same(*r, expected);
    ASSERT_EQ(diags.size(), 1u);
    EXPECT_EQ(diags[0].message, "merged 2 vertices");
    EXPECT_EQ(diags[0].where.byte_offset, 12u);
}

TEST(DecodeGuardMesh, EmptyMeshAndErrorsComeBack) {
    const ReadOptions ro;
    Diagnostics diags;
    auto empty =
        detail::run_guarded_mesh([](const detail::ReadContext&) -> Result<Mesh> { return Mesh{}; },
                                 context(ro, diags), "Test");
    ASSERT_TRUE(empty) << empty.error().to_string();
    EXPECT_TRUE(empty->positions.empty());
    auto err = detail::run_guarded_mesh(
        [](const detail::ReadContext& c) -> Result<Mesh> {
            return make_error(ErrorCode::Parse, "bad mesh", c.at(3, 4));
        },
        context(ro, diags), "Test");
    ASSERT_FALSE(err);
    EXPECT_EQ(err.error().message, "bad mesh");
    EXPECT_EQ(err.error().where.line, 3u);
}

TEST(DecodeGuardMesh, CrashWhileDecodingAMeshIsAParseError) {
    const ReadOptions ro;
    Diagnostics diags;
    auto r = detail::run_guarded_mesh(
        [](const detail::ReadContext&) -> Result<Mesh> {
            ::signal(SIGSEGV, SIG_DFL);
            ::raise(SIGSEGV);
            return Mesh{};
        },
        context(ro, diags), "Test");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse) << r.error().to_string();
    EXPECT_NE(r.error().message.find("crashed"), std::string::npos);
}

TEST(DecodeGuardMesh, MeshOverTheMemoryBudgetIsALimitError) {
    ReadOptions ro;
    ro.limits.max_decode_memory = 32ull << 20;
    Diagnostics diags;
    auto r = detail::run_guarded_mesh(
        [](const detail::ReadContext&) -> Result<Mesh> {
            Mesh m;
            m.positions.resize(std::size_t{64} << 20);  // 768 MiB
            return m;
        },
        context(ro, diags), "Test");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded) << r.error().to_string();
}

TEST(DecodeGuardMesh, IsolationOffRunsInThisProcessWithTheSameResult) {
    ReadOptions ro;
    ro.limits.isolate_decoders = false;
    Diagnostics diags;
    const auto self = ::getpid();
    auto r = detail::run_guarded_mesh(
        [&](const detail::ReadContext&) -> Result<Mesh> {
            EXPECT_EQ(::getpid(), self);
            return sample_mesh();
        },
        context(ro, diags), "Test");
    ASSERT_TRUE(r);
    expect_same(*r, sample_mesh());
}

}  // namespace
}  // namespace meshpost::test
