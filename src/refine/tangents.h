// SPDX-License-Identifier: Apache-2.0
// Tangent frames regenerated from refined geometry (glTF TANGENT: xyz unit, w = ±1).
//
// This work is based on:
//   E. Lengyel. Computing tangent space basis vectors for an arbitrary mesh (2001):
//   per-triangle dP/du, dP/dv from the UV parametrisation, summed per vertex,
//   Gram-Schmidt against the normal, handedness from the bitangent.
//   (MikkTSpace's basic mode does the same with angle weights; we weight by area.)
#pragma once

#include "meshpost/mesh.h"

namespace meshpost::detail {

/// Recomputes every Tangent channel from positions, the first Normal channel (else
/// area-weighted vertex normals) and the first TexCoord channel, in the tangent
/// channel's own binding: corners that share a tangent value sum their triangles.
/// A value with no usable triangle (zero UV area) keeps its direction
/// orthogonalised against the normal (or any unit vector orthogonal to it).
/// \return false (mesh unchanged) when there is no 2-component TexCoord channel.
bool regenerate_tangents(Mesh& mesh);

}  // namespace meshpost::detail
