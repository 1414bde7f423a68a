// SPDX-License-Identifier: Apache-2.0
// Corner-table connectivity of a triangle mesh, built in linear time.
//
// Half-edge h is corner h = 3f + k: it runs from indices[h] to indices[next(h)].
// twin[h] is the opposite half-edge of a manifold, consistently oriented edge, or
// kInvalidIndex where the mesh has a boundary, a non-manifold edge (3+ faces) or
// two faces of opposite orientation; the last two are "cut" edges (SPEC §2.5).
// Every unordered vertex pair that bounds a face gets one edge id.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <new>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "core/huge_pages.h"
#include "meshpost/mesh.h"

namespace meshpost::detail {

inline constexpr std::uint32_t next_corner(std::uint32_t h) noexcept {
    return h % 3 == 2 ? h - 2 : h + 1;
}
inline constexpr std::uint32_t prev_corner(std::uint32_t h) noexcept {
    return h % 3 == 0 ? h + 2 : h - 1;
}

/// An allocator that leaves elements default-initialised (for trivial types: not
/// written) when a table is sized, for tables that are then written in full: the
/// zero-fill would be a pass over tens of MB on a large mesh. Large blocks are
/// whole, aligned huge pages (core/huge_pages.h allocate_huge).
template <class T>
struct UninitializedAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = UninitializedAllocator<U>;
    };
    UninitializedAllocator() = default;
    template <class U>
    UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
        if (n * sizeof(T) >= kHugePageAdviceBytes)
            return static_cast<T*>(allocate_huge(n * sizeof(T)));
        return std::allocator<T>::allocate(n);
    }
    void deallocate(T* p, std::size_t n) noexcept {
        if (n * sizeof(T) >= kHugePageAdviceBytes)
            free_huge(p, n * sizeof(T));
        else
            std::allocator<T>::deallocate(p, n);
    }
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};
/// A per-half-edge or per-entry table: resize() does not write.
template <class T>
using Table = std::vector<T, UninitializedAllocator<T>>;

enum class VertexKind : std::uint8_t {
    Isolated,     ///< in no face
    Interior,     ///< one closed fan of manifold edges
    Boundary,     ///< one open fan
    NonManifold,  ///< several fans, or a fan touching a cut edge
};

enum EdgeFlag : std::uint8_t {
    kEdgeBoundary = 1,     ///< one face
    kEdgeNonManifold = 2,  ///< 3+ faces, or two faces of opposite orientation
    kEdgeCrease = 4,       ///< a manifold edge cut on purpose (RefineOptions::keep_creases)
};

/// Decides whether the manifold edge between half-edges h and t is a crease.
using CreaseTest = std::function<bool(std::uint32_t h, std::uint32_t t)>;

struct Connectivity {
    std::uint32_t vertex_count = 0;
    std::uint32_t face_count = 0;
    std::uint32_t edge_count = 0;
    Table<std::uint32_t> twin;  ///< per half-edge
    /// Per half-edge: the vertex of twin's face off the edge (indices[prev(twin)]),
    /// or kInvalidIndex without twin; the butterfly's wings without a walk.
    Table<std::uint32_t> across;
    Table<std::uint32_t> edge_of;    ///< per half-edge: edge id
    Table<std::uint32_t> edge_half;  ///< per edge: its first half-edge
    Table<std::uint8_t> edge_flags;  ///< per edge: EdgeFlag bits
    Table<VertexKind> vertex_kind;
    /// Interior: any outgoing half-edge. Boundary: the outgoing half-edge that
    /// starts the fan (rotating with twin(prev(h)) visits the whole fan).
    Table<std::uint32_t> vertex_out;
    /// Interior: number of ring vertices (= faces). Boundary: faces + 1.
    Table<std::uint32_t> valence;
    /// Per vertex: the other endpoints of its boundary/cut edges (first two), and
    /// how many such edges it has.
    Table<std::uint32_t> boundary_next;  ///< 2 per vertex
    Table<std::uint8_t> boundary_degree;
    std::uint32_t boundary_edges = 0;
    std::uint32_t nonmanifold_edges = 0;
    std::uint32_t nonmanifold_vertices = 0;
    std::uint32_t degenerate_faces = 0;  ///< faces with a repeated vertex

    std::uint32_t origin(const Mesh& m, std::uint32_t h) const noexcept { return m.indices[h]; }
    /// Next outgoing half-edge around origin(h), counter-clockwise; kInvalid at a boundary.
    std::uint32_t rotate(std::uint32_t h) const noexcept { return twin[prev_corner(h)]; }
};

/// Builds the connectivity. O(V + F) time, a fixed number of flat arrays.
/// \pre indices in range (validate()).
/// Edges for which `crease` returns true are cut like boundaries (kEdgeCrease).
/// Without creases, pairs the half-edges on up to `threads` threads (meshes of
/// 65,536 faces or more); the result is the same for any count.
Connectivity build_connectivity(const Mesh& mesh, const CreaseTest& crease = {},
                                unsigned threads = 1);

/// Cuts, in a connectivity built without crease test, the manifold edges for which
/// `crease` returns true (a symmetric test: it is asked once per edge, with the
/// half-edge of lower index first), as build_connectivity(mesh, crease) would:
/// the result is equal to it field by field, without its general path
/// (twice the time on a 1.1M-face level). False, and `c` unchanged, if none is a
/// crease.
bool cut_creases(const Mesh& mesh, Connectivity& c, const CreaseTest& crease);

/// The same, always on the general path (each edge searched from both endpoints'
/// lists), which build_connectivity() skips for meshes without degenerate faces,
/// creases or vertices of high degree; tests compare the two.
Connectivity build_connectivity_general(const Mesh& mesh, const CreaseTest& crease = {});

/// What deriving the connectivity of a uniform split reads of its parent, copied
/// into one block of its own pages: a level keeps this (not its tables, which it
/// frees before its largest allocation as usual) for the next level, whose free
/// of it gives the memory back whatever the heap's state. Freed blocks in the
/// heap's middle would stay resident and raise the next level's peak.
class PackedParent {
public:
    /// The copy, or empty when the parent is not clean: a non-manifold, cut or
    /// crease edge, a non-manifold vertex, a degenerate face, or a two-face closed
    /// "pillow" (an interior vertex of valence 2, whose split makes a non-manifold
    /// edge). `indices` are the parent mesh's, `c` its connectivity.
    static std::optional<PackedParent> pack(std::span<const std::uint32_t> indices,
                                            const Connectivity& c);
    PackedParent(PackedParent&& o) noexcept { swap(o); }
    PackedParent& operator=(PackedParent&& o) noexcept {
        PackedParent taken(std::move(o));  // o is left empty, this one's block freed
        swap(taken);
        return *this;
    }
    ~PackedParent();

    std::uint32_t vertex_count = 0, face_count = 0, edge_count = 0, boundary_edges = 0;
    /// Per half-edge: the parent's indices, twin and edge_of; per edge: edge_half;
    /// per vertex: vertex_out, valence and vertex_kind; in this order in the block.
    const std::uint32_t* indices() const { return block_; }
    const std::uint32_t* twin() const { return block_ + half_edges(); }
    const std::uint32_t* edge_of() const { return block_ + 2 * half_edges(); }
    const std::uint32_t* edge_half() const { return block_ + 3 * half_edges(); }
    const std::uint32_t* vertex_out() const { return edge_half() + edge_count; }
    const std::uint32_t* valence() const { return vertex_out() + vertex_count; }
    const VertexKind* vertex_kind() const {
        return reinterpret_cast<const VertexKind*>(valence() + vertex_count);
    }

private:
    PackedParent() = default;
    std::size_t half_edges() const { return 3 * std::size_t(face_count); }
    void swap(PackedParent& o) noexcept {
        std::swap(vertex_count, o.vertex_count);
        std::swap(face_count, o.face_count);
        std::swap(edge_count, o.edge_count);
        std::swap(boundary_edges, o.boundary_edges);
        std::swap(block_, o.block_);
        std::swap(bytes_, o.bytes_);
    }
    std::uint32_t* block_ = nullptr;
    std::size_t bytes_ = 0;
};

/// The connectivity of `child`, the uniform split of the packed parent as refine
/// emits it (every edge split; the new vertex of parent edge e is
/// parent.vertex_count + e; parent face f -> child faces 4f .. 4f+3 as (c0 m0 m2)
/// (m0 c1 m1) (m2 m1 c2) (m0 m1 m2)), derived in a few passes over the parent's
/// faces instead of being built from the child's 4x larger lists. Equal, field by
/// field, to build_connectivity(child). Empty if `child` has not the split's sizes.
std::optional<Connectivity> derive_uniform_connectivity(const PackedParent& parent,
                                                        const Mesh& child);

}  // namespace meshpost::detail
