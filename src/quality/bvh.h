// An axis-aligned bounding-box tree over the triangles of a mesh, for exact
// closest-point queries (surface distance, quality/metrics.cpp).
//
// Flat arrays: nodes in depth-first order (the left child follows its parent,
// the right child is stored by index), triangles copied in leaf order so a leaf
// reads one contiguous block. Split: the median of the triangle centroids along
// the longest axis of their bounds (balanced, depth ~log2(F/kLeafSize)).
// Closest point on a triangle: Ericson, Real-Time Collision Detection (2005) §5.1.5.
#pragma once

#include <cstdint>
#include <vector>

#include "core/math.h"
#include "meshpost/mesh.h"

namespace meshpost::detail {

/// The point of triangle abc closest to p (degenerate triangles included: then
/// the closest point of its edges).
Vec3d closest_point_on_triangle(Vec3d p, Vec3d a, Vec3d b, Vec3d c) noexcept;

class TriangleBvh {
public:
    static constexpr std::uint32_t kLeafSize = 4;

    /// Builds the tree over every face of `mesh`.
    /// \pre indices in range (validate(mesh) succeeds). O(F log F).
    explicit TriangleBvh(const Mesh& mesh);

    struct Hit {
        double distance2 = 0;                ///< squared distance to the closest point
        Vec3d point;                         ///< the closest point
        std::uint32_t face = kInvalidIndex;  ///< its face (index into the mesh)
    };

    /// The closest point of the surface to p. `hint` (a face index, or
    /// kInvalidIndex) seeds the search radius; a nearby face makes the query fast.
    /// \pre the mesh has at least one face.
    Hit closest(Vec3d p, std::uint32_t hint = kInvalidIndex) const noexcept;

    std::size_t face_count() const noexcept { return order_.size(); }

private:
    struct Node {
        float lo[3], hi[3];
        std::uint32_t right_or_first;  ///< interior: right child; leaf: first triangle slot
        std::uint32_t count;           ///< 0 for interior nodes
    };
    double box_distance2(const Node& n, Vec3d p) const noexcept;
    void test_triangle(std::uint32_t slot, Vec3d p, Hit& best) const noexcept;

    std::vector<Node> nodes_;
    std::vector<std::uint32_t> order_;  ///< slot -> face
    std::vector<std::uint32_t> slot_;   ///< face -> slot
    std::vector<float> tris_;           ///< 9 floats per slot: a, b, c
};

}  // namespace meshpost::detail
