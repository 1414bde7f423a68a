// OpenMesh's ModifiedButterflyT as the oracle for uniform refinement of closed
// meshes (SPEC §6): every vertex matches to 1e-5 of the bounding-box diagonal.
#include <gtest/gtest.h>

#include <OpenMesh/Tools/Subdivider/Uniform/ModifiedButterFlyT.hh>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "helpers.h"
#include "meshpost/experiment/openmesh_bridge.h"
#include "meshpost/io.h"
#include "meshpost/refine.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

Mesh openmesh_butterfly(const Mesh& m, int levels) {
    OpenMeshTriMesh om = to_openmesh(m);
    OpenMesh::Subdivider::Uniform::ModifiedButterflyT<OpenMeshTriMesh> mbs;
    mbs.attach(om);
    mbs(static_cast<std::size_t>(levels));
    mbs.detach();
    return from_openmesh(om);
}

// Every point of `a` has a point of `b` within tol, and vice versa (the point sets
// are equal up to order); sorts by x and scans a window.
void expect_same_points(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b, double tol) {
    ASSERT_EQ(a.size(), b.size());
    auto matched = [tol](const std::vector<Vec3f>& from, std::vector<Vec3f> to) {
        std::sort(to.begin(), to.end(), [](const Vec3f& p, const Vec3f& q) { return p.x < q.x; });
        std::size_t missing = 0;
        for (const Vec3f& p : from) {
            auto it = std::lower_bound(to.begin(), to.end(), float(p.x - tol),
                                       [](const Vec3f& q, float x) { return q.x < x; });
            bool found = false;
            for (; it != to.end() && it->x <= p.x + tol; ++it)
                if (std::fabs(it->y - p.y) <= tol && std::fabs(it->z - p.z) <= tol) {
                    found = true;
                    break;
                }
            missing += !found;
        }
        return missing;
    };
    EXPECT_EQ(matched(a, b), 0u);
    EXPECT_EQ(matched(b, a), 0u);
}

void check(const Mesh& m, int levels) {
    RefineOptions o;
    o.levels = levels;
    o.uniform = true;
    o.tension = Tension::off();
    auto ours = refine(m, o);
    ASSERT_TRUE(ours) << ours.error().to_string();
    const Mesh theirs = openmesh_butterfly(m, levels);
    EXPECT_EQ(ours->mesh.face_count(), theirs.face_count());
    // Old vertices keep their indices in both.
    for (std::size_t i = 0; i < m.vertex_count(); ++i)
        EXPECT_EQ(ours->mesh.positions[i], theirs.positions[i]);
    expect_same_points(ours->mesh.positions, theirs.positions,
                       1e-5 * bounds(m.positions).diagonal());
}

}  // namespace

TEST(OracleOpenMesh, UniformMatchesModifiedButterflyOnClosedShapes) {
    const std::pair<const char*, Mesh> shapes[] = {
        {"tetrahedron", tetrahedron()}, {"octahedron", octahedron()},
        {"icosahedron", icosahedron()}, {"icosphere2", icosphere(2)},
        {"torus", torus(16, 10)},       {"cube", cube()},
        {"bipyramid5", bipyramid(5)},   {"bipyramid7", bipyramid(7)},
        {"bipyramid8", bipyramid(8)},   {"bipyramid12", bipyramid(12)},
        {"bumpy", bumpy_sphere(2, 3)},
    };
    for (const auto& [name, m] : shapes) {
        SCOPED_TRACE(name);
        check(m, 1);
        check(m, 2);
    }
}

TEST(OracleOpenMesh, UniformMatchesOnSharedModels) {
    const char* models[] = {"common-3d-test-models/cow.obj", "common-3d-test-models/spot.obj",
                            "libigl-tutorial-data/3holes.off",
                            "libigl-tutorial-data/decimated-knight.off",
                            "common-3d-test-models/fandisk.obj"};
    int ran = 0;
    for (const char* rel : models) {
        const auto path = shared_model(rel);
        if (path.empty()) continue;
        auto d = read_scene(path);
        if (!d && d.error().code == ErrorCode::Unsupported)
            GTEST_SKIP() << "OBJ/OFF reader not built";
        ASSERT_TRUE(d) << d.error().to_string();
        ASSERT_FALSE(d->scene.shapes.empty());
        SCOPED_TRACE(rel);
        std::size_t rejected = 0;
        (void)to_openmesh(d->scene.shapes[0].mesh, &rejected);
        if (rejected) {
            std::printf(
                "note: %s has %zu faces OpenMesh cannot hold (non-manifold); not an oracle case\n",
                rel, rejected);
            continue;
        }
        check(d->scene.shapes[0].mesh, 1);
        ++ran;
    }
    if (ran == 0) GTEST_SKIP() << "../shared/models is absent: no real meshes to compare";
}
