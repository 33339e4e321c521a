// GLSL 330 core sources of the scene renderer (internal to render/, not a public header): the lit
// scene (facades with their procedural windows, and plain surfaces), and the sky gradient drawn
// behind everything.
#pragma once

namespace fsd::render::shaders {

extern const char* const kSceneVertex;
extern const char* const kFacadeFragment;  // surfaces with windows
extern const char* const kPlainFragment;   // everything else
extern const char* const kSkyVertex;
extern const char* const kSkyFragment;

}  // namespace fsd::render::shaders
