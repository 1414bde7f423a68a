// SPDX-License-Identifier: Apache-2.0
// meshpost — umbrella header: the core library (meshpost::meshpost). The paper
// experiment's tooling (render, simplify, the OpenMesh bridge) is in
// meshpost/experiment/ and the meshpost::experiment target, not included here.
#pragma once

#include "meshpost/inspect.h"
#include "meshpost/io.h"
#include "meshpost/mesh.h"
#include "meshpost/quality.h"
#include "meshpost/refine.h"
#include "meshpost/result.h"
#include "meshpost/scene.h"
#include "meshpost/version.h"
