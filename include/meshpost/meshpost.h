// meshpost — umbrella header.
#pragma once

#include "meshpost/io.h"
#include "meshpost/mesh.h"
#include "meshpost/refine.h"
#include "meshpost/result.h"
#include "meshpost/scene.h"
#include "meshpost/version.h"
