#include "render/detail/scene_shaders.h"

namespace fsd::render::shaders {

// llvmpipe runs every side of a branch for every fragment (lanes are masked, not skipped), so
// the window styles are one branch-free formula whose parameters the vertex shader picks per
// style (flat varyings), and surfaces without windows get their own, cheaper program.
// Surfaces (render/scene_mesh.h): 0 plain, 1 grid, 2 louvered, 3 fan, 4 ribbon, 5 glass,
// 6 ground, 7 street.
const char* const kSceneVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_cell;
layout(location = 3) in vec4 a_color;  // rgb + surface / 255
uniform mat4 u_view_proj;
uniform vec3 u_eye;
uniform vec3 u_sun;
uniform vec3 u_haze;
uniform vec3 u_zenith;
// Light, facing and the mirrored sky vary slowly over a face: per vertex, which leaves the
// fragments (most of llvmpipe's time) only the window pattern and the fog.
out vec3 v_eye_offset;  // eye - position: the fog's distance
out vec2 v_cell;
out vec3 v_lit;         // the vertex colour, lit
out float v_facing;     // |cos| of the angle between the view and the normal
out vec3 v_sky;         // what a glass facade mirrors here
// The window opening in a cell (lo.xy, hi.xy) and the style's switches: louvres, fan, glass,
// and the share of a cell that is window (for the distant average).
flat out vec4 v_box;
flat out vec4 v_style;
const vec4 kBox[6] = vec4[6](vec4(2.0, 2.0, -1.0, -1.0),     // none: no opening
                             vec4(0.22, 0.24, 0.78, 0.80),   // grid
                             vec4(0.10, 0.12, 0.90, 0.88),   // louvered
                             vec4(0.0, 0.0, 1.0, 1.0),       // fan (the half disc decides)
                             vec4(0.04, 0.30, 2.0, 0.76),    // ribbon: one band, thin mullions
                             vec4(0.035, 0.05, 2.0, 2.0));   // glass: all but the mullions
const vec4 kStyle[6] = vec4[6](vec4(0.0, 0.0, 0.0, 0.0), vec4(0.0, 0.0, 0.0, 0.31),
                               vec4(1.0, 0.0, 0.0, 0.61), vec4(0.0, 1.0, 0.0, 0.22),
                               vec4(0.0, 0.0, 0.0, 0.44), vec4(0.0, 0.0, 1.0, 0.92));
void main() {
  gl_Position = u_view_proj * vec4(a_position, 1.0);
  vec3 n = a_normal;
  v_eye_offset = u_eye - a_position;
  vec3 view = normalize(v_eye_offset);
  float light = 0.40 + 0.20 * (0.5 + 0.5 * n.z) + 0.55 * max(dot(n, u_sun), 0.0);
  v_lit = a_color.rgb * light;
  v_cell = a_cell;
  v_facing = abs(dot(view, n));
  vec3 refl = reflect(-view, n);
  float glint = max(dot(refl, u_sun), 0.0);
  glint *= glint; glint *= glint; glint *= glint; glint *= glint;
  float grazing = 1.0 - v_facing;
  v_sky = (0.15 + 0.45 * grazing * grazing * grazing) *
              mix(u_haze, u_zenith, clamp(refl.z * 2.0, 0.0, 1.0)) + 0.4 * glint;
  int s = clamp(int(a_color.a * 255.0 + 0.5), 0, 5);
  v_box = kBox[s];
  v_style = kStyle[s];
}
)";

const char* const kFacadeFragment = R"(#version 330 core
in vec3 v_eye_offset;
in vec2 v_cell;
in vec3 v_lit;
in float v_facing;
in vec3 v_sky;
flat in vec4 v_box;
flat in vec4 v_style;
uniform vec3 u_haze;
uniform vec3 u_zenith;
uniform float u_fog_inv2;
out vec4 o_color;

void main() {
  vec3 wall = v_lit;
  vec2 f = fract(v_cell);
  vec2 fw = fwidth(v_cell);
  // 0 while a cell spans many pixels, 1 once it shrinks to a few: then the average colour.
  float blur = clamp((max(fw.x, fw.y) - 0.18) * 4.0, 0.0, 1.0);
  // A dark pane that mirrors a little sky at grazing angles.
  vec3 pane = vec3(0.06, 0.08, 0.11) + 0.35 * (1.0 - v_facing) * u_zenith;

  // Glass mullions are thin: at least a pixel wide, or they break up into dashes.
  vec2 lo = max(v_box.xy, fw * v_style.z);
  vec2 in_box = step(lo, f) * step(f, v_box.zw);
  float opening = in_box.x * in_box.y;
  // Louvres: light horizontal slats across the opening, dark gaps between them.
  vec3 slat = wall * 0.65 + vec3(0.28) * (0.5 + 0.5 * v_facing);
  // Slats are finer than the cells: they fade to their average sooner.
  float slat_blur = clamp((fw.y * 4.0 - 0.35) * 3.0, 0.0, 1.0);
  float gap = mix(1.0, mix(step(0.55, fract(f.y * 4.0)), 0.45, slat_blur), v_style.x);
  vec3 inside = mix(slat, pane, gap);
  // Fan: a half disc with five radiating mullions, a hub and a rim.
  vec2 p = f - vec2(0.5, 0.18);
  float r2 = dot(p, p);
  float disc = step(0.0, p.y) * step(r2, 0.1764);
  float spoke = min(min(abs(p.x), min(abs(0.866 * p.y - 0.5 * p.x), abs(0.866 * p.y + 0.5 * p.x))),
                    min(abs(0.5 * p.y - 0.866 * p.x), abs(0.5 * p.y + 0.866 * p.x)));
  float frame = max(step(spoke, 0.025), max(step(r2, 0.0049), step(0.1369, r2)));
  opening = mix(opening, disc, v_style.y);
  inside = mix(inside, mix(pane, wall * 1.1, frame), v_style.y);
  // Glass: the facade's colour turned bluish, mirroring the sky.
  vec3 glass = mix(wall, vec3(0.24, 0.37, 0.52), 0.7) + v_sky;
  inside = mix(inside, glass, v_style.z);

  vec3 pattern = mix(wall, inside, opening);
  vec3 inside_average = mix(mix(slat, pane, mix(1.0, 0.45, v_style.x)), glass, v_style.z);
  vec3 average = mix(wall, inside_average, v_style.w);
  vec3 color = mix(pattern, average, blur);
  float visibility = exp(-dot(v_eye_offset, v_eye_offset) * u_fog_inv2);
  o_color = vec4(mix(u_haze, color, visibility), 1.0);
}
)";

const char* const kPlainFragment = R"(#version 330 core
in vec3 v_eye_offset;
in vec3 v_lit;
uniform vec3 u_haze;
uniform float u_fog_inv2;
out vec4 o_color;
void main() {
  float visibility = exp(-dot(v_eye_offset, v_eye_offset) * u_fog_inv2);
  o_color = vec4(mix(u_haze, v_lit, visibility), 1.0);
}
)";

// A full-screen triangle at the far plane; only pixels that nothing covered pass the depth test.
const char* const kSkyVertex = R"(#version 330 core
uniform vec3 u_forward;
uniform vec3 u_right;  // scaled by tan(half horizontal fov)
uniform vec3 u_up;     // scaled by tan(half vertical fov), signed for the row order
out vec3 v_dir;
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  v_dir = u_forward + p.x * u_right + p.y * u_up;
  gl_Position = vec4(p, 1.0, 1.0);
}
)";

const char* const kSkyFragment = R"(#version 330 core
in vec3 v_dir;
uniform vec3 u_haze;
uniform vec3 u_zenith;
uniform vec3 u_far_ground;
out vec4 o_color;
void main() {
  vec3 d = normalize(v_dir);
  float up = sqrt(max(d.z, 0.0));
  vec3 c = d.z >= 0.0 ? mix(u_haze, u_zenith, up)
                      : mix(u_haze, u_far_ground, clamp(-d.z * 5.0, 0.0, 1.0));
  o_color = vec4(c, 1.0);
}
)";

}  // namespace fsd::render::shaders
