// render/: what the slow system sees and what a person looks at. OSMesa off-screen context,
// the scene renderer (first-person RGB and GL depth through the worlds/ camera), top-down maps
// and montages. Never includes Bullet or OctoMap. (Headers arrive with the rendering issue.)
#pragma once
