// render/: what the slow system sees and what a person looks at. OSMesa off-screen context,
// the scene renderer (first-person RGB and GL depth through the worlds/ camera), top-down maps
// and montages. Never includes Bullet or OctoMap. This header gathers the module's public parts.
#pragma once

#include "render/gl_context.h"
#include "render/image_io.h"
#include "render/montage.h"
#include "render/scene_mesh.h"
#include "render/scene_renderer.h"
#include "render/top_down_map.h"
