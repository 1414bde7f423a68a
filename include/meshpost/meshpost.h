// meshpost — umbrella header.
#pragma once

#include "meshpost/io.h"
#include "meshpost/mesh.h"
#include "meshpost/quality.h"
#include "meshpost/refine.h"
#include "meshpost/render.h"
#include "meshpost/result.h"
#include "meshpost/scene.h"
#include "meshpost/simplify.h"
#include "meshpost/version.h"
