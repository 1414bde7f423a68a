// SPDX-License-Identifier: Apache-2.0
// ROUTEs (kept text) into the coordinates and normals of refined shapes.
#pragma once

#include <vector>

#include "meshpost/result.h"
#include "meshpost/scene.h"

namespace meshpost::detail {

/// One warning for each ROUTE (classic or XML kept text) whose destination is the DEF'd
/// Coordinate (or Normal: a NormalInterpolator's) of a shape whose vertex count changed
/// (`changed[i]` for Scene::shapes[i]): a CoordinateInterpolator routed there sets keyframes of the
/// old size, so the animation no longer fits the refined mesh (its keyframes are not refined).
/// Returns how many.
std::size_t warn_routes_into_changed_coordinates(const Scene& scene,
                                                 const std::vector<bool>& changed,
                                                 Diagnostics& diagnostics);

}  // namespace meshpost::detail
