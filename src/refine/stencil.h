// SPDX-License-Identifier: Apache-2.0
// Modified butterfly edge points (SPEC §2) with the tension factor (SPEC §4).
//
// This work is based on:
//   D. Zorin, P. Schröder, W. Sweldens. Interpolating subdivision for meshes with
//   arbitrary topology. SIGGRAPH 1996 (the modified butterfly, rules 1-4).
//   B. Cheang, Y. Dong, Y. Li, C.-C. J. Kuo. Postprocessing of compressed 3D
//   graphic data. JVCIR 11, 2000, §4.2-4.3 (tension factor, sharp features).
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/math.h"
#include "meshpost/refine.h"
#include "refine/connectivity.h"

namespace meshpost::detail {

/// The refiner's double-precision point: core/math.h's Vec3d, under the short name
/// the hot loops use.
using D3 = Vec3d;

/// Which rule produced an edge point (for statistics and tests).
enum class StencilRule : std::uint8_t {
    TenPoint,          ///< both endpoints regular (rule 1)
    OneExtraordinary,  ///< rule 2 at one endpoint
    Average,           ///< rule 3 (both extraordinary, or tension at both)
    Boundary,          ///< rule 4, 4-point along the boundary
    Fallback,          ///< 8-point with reflected missing vertices (documented fallback)
};

/// Valence-K weights s_0..s_{K-1} of rule 2 (q = 3/4 is implicit).
void valence_weights(std::uint32_t k, std::span<double> s) noexcept;

/// One weight of an edge stencil: the new point is sum(weight * position[vertex]).
struct StencilTerm {
    std::uint32_t vertex;
    double weight;
};

class StencilEvaluator {
public:
    /// `features`: RefineRules::Features in adaptive mode (the offset bound and the
    /// corner test along creases and boundaries; reads face_normals).
    StencilEvaluator(const Mesh& mesh, const Connectivity& conn, const RefineOptions& options,
                     std::span<const D3> face_normals, bool features = false);

    /// The new point on edge e; sets `rule` and `tension_acted`.
    D3 edge_point(std::uint32_t e, StencilRule& rule, bool& tension_acted) const {
        return half_edge_point(conn_.edge_half[e], rule, tension_acted);
    }
    /// The same, with h = edge_half[e] known (the uniform loop walks the faces).
    D3 half_edge_point(std::uint32_t h, StencilRule& rule, bool& tension_acted) const {
        const D3 q = rule_point(h, rule, tension_acted);
        return features_ ? bounded(h, q, nullptr) : q;
    }

    /// The rules of SPEC §2 and §4 (and the corner fallback of the feature rules),
    /// before the offset bound.
    D3 rule_point(std::uint32_t h, StencilRule& rule, bool& tension_acted) const;
    bool features() const noexcept { return features_; }

    /// Feature rules: the factor s in [0, 1] that brings point q of the edge of h
    /// within the offset bound of its midpoint m (m + s (q - m); 1 = unchanged), and
    /// that point.
    D3 bounded(std::uint32_t h, const D3& q, double* scale) const;
    /// Faces whose normals' dot product is at least this are coplanar (flat faces).
    static constexpr double kCoplanar = 1 - 1e-9;

    /// The weights edge_point(e) applies, appended to `out`: the same rule and
    /// tension decision, with reflected missing vertices expanded into their
    /// vertices. Used to interpolate other channels with the position's stencil.
    void edge_stencil(std::uint32_t e, std::vector<StencilTerm>& out) const;

    /// An interior vertex of valence over max_stencil_valence (its edges take the
    /// other endpoint's rule or the fallback).
    bool over_valence(std::uint32_t v) const noexcept { return class_[v] == kOverValence; }

    /// Rule 2 (valence rule) at the origin of half-edge h, without tension (for tests).
    D3 valence_point(std::uint32_t h) const { return valence_rule(h, nullptr, 0, 0); }

private:
    /// How a manifold edge's point is evaluated, and with which rule (SPEC §2) and
    /// tension (SPEC §4): select_rule(), the one place the rule is chosen.
    enum class Eval : std::uint8_t { Point, Boundary, EightPoint, ValenceH, ValenceT, Average };
    struct RuleChoice {
        Eval eval = Eval::EightPoint;
        StencilRule rule = StencilRule::TenPoint;
        bool tension = false;
        double ne[3] = {0, 0, 0};  ///< with tension: the edge normal n_e
        double la1 = 0, la2 = 0, lb1 = 0, lb2 = 0;
    };
    /// The rule of the manifold edge of half-edge h (twin t, from a to b), for plan()
    /// (attribute stencils). rule_point() (positions) makes the same choice from the
    /// same two parts without storing it, so the two never disagree.
    RuleChoice select_rule(std::uint32_t h, std::uint32_t t, std::uint32_t a,
                           std::uint32_t b) const;
    bool tension_rule(std::uint32_t h, std::uint32_t t, std::uint32_t a, std::uint32_t b, bool ca,
                      bool cb, RuleChoice& r) const;
    static Eval plain_rule(bool ca, bool cb, bool ra, bool rb, StencilRule& rule) noexcept;
    /// Which rule an edge uses (edge_stencil).
    struct Plan {
        using Eval = StencilEvaluator::Eval;
        Eval eval = Eval::Point;
        StencilRule rule = StencilRule::Boundary;
        std::uint32_t h = 0, t = 0, a = 0, b = 0;
        RuleChoice choice;  ///< manifold edges: select_rule()
    };
    Plan plan(std::uint32_t e) const;
    void plan_terms(std::uint32_t e, std::vector<StencilTerm>& out) const;
    /// The vertex after v along the boundary or crease curve, away from `other`, or
    /// kInvalidIndex where there is none or (feature rules) v is a corner: the curve
    /// turns there by more than the feature angle. `cos_turn` gets the turn's cosine
    /// (1 at a corner or without a neighbour).
    std::uint32_t curve_next(std::uint32_t v, std::uint32_t other, double& cos_turn) const;
    void valence_terms(std::uint32_t h, const double* tension_normal, double l1, double l2,
                       double scale, std::vector<StencilTerm>& out) const;
    void eight_point_terms(std::uint32_t h, std::vector<StencilTerm>& out) const;
    void boundary_terms(std::uint32_t a, std::uint32_t b, std::vector<StencilTerm>& out) const;
    /// Per vertex, which rules it can use (one byte, so the hot loop reads one small
    /// array instead of vertex_kind and valence).
    enum : std::uint8_t { kNotCapable, kCapable, kRegular, kOverValence };
    std::uint8_t classify(std::uint32_t v) const noexcept;
    bool stencil_capable(std::uint32_t v) const noexcept {
        return class_[v] == kCapable || class_[v] == kRegular;
    }
    /// Rule 2's weights for valence k (see stencil.cpp).
    const double* ring_weights(std::uint32_t k) const;
    /// Rule 2 at endpoint (origin of h), with the ring starting at dest(h).
    /// With tension, ring weights are scaled by t_E and renormalised.
    D3 valence_rule(std::uint32_t h, const double* tension_normal, double l1, double l2) const;
    bool tension_needed(std::uint32_t h, const D3& n_e, double l1, double l2) const;
    D3 eight_point(std::uint32_t h) const;
    D3 boundary_point(std::uint32_t a, std::uint32_t b) const;
    /// The sagitta and error bounds of bounded() on the offset d (length dl) from m.
    D3 bounded_offset(std::uint32_t h, const D3& m, const D3& d, double dl, const D3& pa,
                      const D3& pb, double* scale) const;
    D3 p(std::uint32_t v) const noexcept {
        const Vec3f& q = mesh_.positions[v];
        return {q.x, q.y, q.z};
    }

    const Mesh& mesh_;
    const Connectivity& conn_;
    const RefineOptions& options_;
    std::span<const D3> face_normals_;
    bool features_ = false;
    /// The unit sum of the face normals around origin(h) on h's side of any cut edge
    /// (a one-sided vertex normal at a crease).
    D3 sector_normal(std::uint32_t h) const;
    double cos_corner_ = -1;  ///< cos(feature_angle)
    double offset_cap_ = 0;   ///< error_slack * position_error (infinite when unknown)
    /// The decimated schedule's edges above soft_feature_angle (cos_soft_) keep
    /// their offsets within soft_cap_ = error_slack * position_error.
    double cos_soft_ = -1;
    double soft_cap_ = std::numeric_limits<double>::infinity();
    std::vector<std::vector<double>> weights_;  ///< per valence, precomputed up to a bound
    std::vector<std::uint8_t> class_;           ///< per vertex: classify()
    std::vector<std::uint8_t> flat_face_;       ///< features: per face, has a coplanar neighbour
    std::vector<std::uint8_t> flat_vertex_;     ///< features: per vertex, on a flat face
    /// Uniform levels: per vertex, where its ring starts in ring_ (kInvalidIndex if
    /// it has none stored: only capable irregular vertices do).
    std::vector<std::uint32_t> ring_begin_;
    std::vector<std::uint32_t> ring_;  ///< ring vertices in rotation order
};

}  // namespace meshpost::detail
