#include "render/scene_renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include "core/error.h"
#include "render/detail/scene_shaders.h"

namespace fsd::render {

using worlds::Vec3;

namespace {

using Mat4 = std::array<double, 16>;  // column-major, as GL

Mat4 toDouble(const std::array<float, 16>& m) {
  Mat4 d;
  for (int i = 0; i < 16; ++i) d[static_cast<std::size_t>(i)] = m[static_cast<std::size_t>(i)];
  return d;
}

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int rr = 0; rr < 4; ++rr) {
      double s = 0;
      for (int k = 0; k < 4; ++k)
        s += a[static_cast<std::size_t>(k * 4 + rr)] * b[static_cast<std::size_t>(c * 4 + k)];
      r[static_cast<std::size_t>(c * 4 + rr)] = s;
    }
  return r;
}

double at(const Mat4& m, int row, int col) {
  return m[static_cast<std::size_t>(col * 4 + row)];
}

// The six planes (a, b, c, d with a*x + b*y + c*z + d >= 0 inside) of a view-projection matrix.
std::array<std::array<double, 4>, 6> frustumPlanes(const Mat4& m) {
  std::array<std::array<double, 4>, 6> planes{};
  for (int i = 0; i < 3; ++i)
    for (int sign = 0; sign < 2; ++sign) {
      auto& p = planes[static_cast<std::size_t>(i * 2 + sign)];
      for (int c = 0; c < 4; ++c)
        p[static_cast<std::size_t>(c)] = at(m, 3, c) + (sign ? -1 : 1) * at(m, i, c);
    }
  return planes;
}

bool outside(const std::array<std::array<double, 4>, 6>& planes, const worlds::Aabb& b) {
  for (const auto& p : planes) {
    // The box corner furthest along the plane normal.
    const double x = p[0] >= 0 ? b.max.x : b.min.x, y = p[1] >= 0 ? b.max.y : b.min.y,
                 z = p[2] >= 0 ? b.max.z : b.min.z;
    if (p[0] * x + p[1] * y + p[2] * z + p[3] < 0) return true;
  }
  return false;
}

GLuint compile(GLenum type, const char* source, const char* what) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    glDeleteShader(s);
    throw Error(std::string("render: the ") + what + " shader does not compile: " + log);
  }
  return s;
}

GLuint link(const char* vertex, const char* fragment, const char* what) {
  const GLuint vs = compile(GL_VERTEX_SHADER, vertex, what);
  const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment, what);
  const GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  glAttachShader(p, fs);
  glLinkProgram(p);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    glDeleteProgram(p);
    throw Error(std::string("render: the ") + what + " program does not link: " + log);
  }
  return p;
}

void setVec3(GLint location, Vec3 v) {
  glUniform3f(location, static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z));
}

constexpr Vec3 kHaze{0.80, 0.85, 0.90};
constexpr Vec3 kZenith{0.33, 0.52, 0.80};
constexpr Vec3 kFarGround{0.56, 0.60, 0.56};

}  // namespace

double depthFromGl(double d, double near_m, double far_m) {
  if (d >= 1.0) return std::numeric_limits<double>::infinity();
  const double n = near_m, f = far_m;
  return 2 * n * f / (f + n - (2 * d - 1) * (f - n));
}

struct SceneRenderer::Impl {
  SceneRendererConfig config;
  worlds::Bounds bounds;
  SceneMesh mesh;  // vertices and indices are dropped after upload; chunks are kept
  std::size_t triangles = 0;
  double upload_ms = 0;
  int chunks_drawn = 0;

  GLuint vao = 0, vbo = 0, ebo = 0, sky_vao = 0;
  GLuint facade_program = 0, plain_program = 0, sky_program = 0;
  GLuint fbo = 0, color_rb = 0, depth_rb = 0;
  int fb_width = 0, fb_height = 0;
  double last_near = 0, last_far = 0;

  struct SceneUniforms {
    GLint view_proj, eye, sun, haze, zenith, fog_inv2;
  } facade_u{}, plain_u{};
  struct SkyUniforms {
    GLint forward, right, up, haze, zenith, far_ground;
  } ku{};

  std::vector<std::pair<double, const MeshChunk*>> visible;

  void upload() {
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(mesh.vertices.size() * sizeof(SceneVertex)),
                 mesh.vertices.data(), GL_STATIC_DRAW);
    glGenBuffers(1, &ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
                 mesh.indices.data(), GL_STATIC_DRAW);
    const GLsizei stride = sizeof(SceneVertex);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(SceneVertex, position)));
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(SceneVertex, normal)));
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(SceneVertex, cell)));
    glEnableVertexAttribArray(3);
    glVertexAttribPointer(3, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride,
                          reinterpret_cast<void*>(offsetof(SceneVertex, color)));
    glBindVertexArray(0);
    glGenVertexArrays(1, &sky_vao);

    facade_program = link(shaders::kSceneVertex, shaders::kFacadeFragment, "facade");
    plain_program = link(shaders::kSceneVertex, shaders::kPlainFragment, "plain");
    sky_program = link(shaders::kSkyVertex, shaders::kSkyFragment, "sky");
    auto sceneUniforms = [](GLuint program) {
      return SceneUniforms{glGetUniformLocation(program, "u_view_proj"),
                           glGetUniformLocation(program, "u_eye"),
                           glGetUniformLocation(program, "u_sun"),
                           glGetUniformLocation(program, "u_haze"),
                           glGetUniformLocation(program, "u_zenith"),
                           glGetUniformLocation(program, "u_fog_inv2")};
    };
    facade_u = sceneUniforms(facade_program);
    plain_u = sceneUniforms(plain_program);
    ku = {glGetUniformLocation(sky_program, "u_forward"),
          glGetUniformLocation(sky_program, "u_right"),
          glGetUniformLocation(sky_program, "u_up"),
          glGetUniformLocation(sky_program, "u_haze"),
          glGetUniformLocation(sky_program, "u_zenith"),
          glGetUniformLocation(sky_program, "u_far_ground")};
  }

  void ensureFramebuffer(int w, int h) {
    if (fbo && w == fb_width && h == fb_height) return;
    if (!fbo) {
      glGenFramebuffers(1, &fbo);
      glGenRenderbuffers(1, &color_rb);
      glGenRenderbuffers(1, &depth_rb);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, color_rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                              depth_rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw Error("render: cannot make a " + std::to_string(w) + "x" + std::to_string(h) +
                  " framebuffer");
    }
    fb_width = w;
    fb_height = h;
  }

  // The far plane reaches every corner of the world's bounds from the eye.
  double farPlane(Vec3 eye) const {
    double far2 = 0;
    for (int i = 0; i < 8; ++i) {
      const Vec3 c{(i & 1) ? bounds.max.x : bounds.min.x, (i & 2) ? bounds.max.y : bounds.min.y,
                   (i & 4) ? bounds.max.z : bounds.min.z};
      far2 = std::max(far2, dot(c - eye, c - eye));
    }
    return std::max(std::sqrt(far2) * 1.01, config.near_m * 100);
  }

  void draw(const worlds::Camera& camera, const worlds::Pose& pose) {
    ensureFramebuffer(camera.width(), camera.height());
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glViewport(0, 0, camera.width(), camera.height());

    const double n = config.near_m, f = farPlane(pose.position);
    last_near = n;
    last_far = f;
    // GL's first row is the bottom one; drawing upside down (clip y negated) makes the rows come
    // back top first, saving a flip of every frame. The negation mirrors the winding too.
    Mat4 proj = toDouble(camera.projectionMatrix(n, f));
    for (int c = 0; c < 4; ++c) proj[static_cast<std::size_t>(c * 4 + 1)] *= -1;
    const Mat4 view_proj = multiply(proj, toDouble(camera.viewMatrix(pose)));
    std::array<float, 16> vp_f;
    for (int i = 0; i < 16; ++i)
      vp_f[static_cast<std::size_t>(i)] =
          static_cast<float>(view_proj[static_cast<std::size_t>(i)]);

    glClearColor(static_cast<float>(kHaze.x), static_cast<float>(kHaze.y),
                 static_cast<float>(kHaze.z), 1);
    glClearDepth(1.0);
    glClearStencil(0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CW);

    const float fog_inv2 =
        config.fog_distance_m > 0
            ? static_cast<float>(1.0 / (config.fog_distance_m * config.fog_distance_m))
            : 0.f;
    for (const auto& [program, u] :
         {std::pair{facade_program, facade_u}, std::pair{plain_program, plain_u}}) {
      glUseProgram(program);
      glUniformMatrix4fv(u.view_proj, 1, GL_FALSE, vp_f.data());
      setVec3(u.eye, pose.position);
      setVec3(u.sun, normalized(config.sun));
      setVec3(u.haze, kHaze);
      setVec3(u.zenith, kZenith);
      glUniform1f(u.fog_inv2, fog_inv2);
    }
    glBindVertexArray(vao);

    // Near chunks first, so that the depth test rejects what they hide before it is shaded.
    const auto planes = frustumPlanes(view_proj);
    visible.clear();
    for (const MeshChunk& c : mesh.building_chunks) {
      if (config.cull && outside(planes, c.bounds)) continue;
      const Vec3 mid = 0.5 * (c.bounds.min + c.bounds.max);
      visible.emplace_back(dot(mid - pose.position, mid - pose.position), &c);
    }
    std::sort(visible.begin(), visible.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    chunks_drawn = static_cast<int>(visible.size());
    glUseProgram(facade_program);
    for (const auto& [d2, c] : visible) drawRange(c->first_index, c->facade_count);
    glUseProgram(plain_program);
    for (const auto& [d2, c] : visible)
      drawRange(c->first_index + c->facade_count, c->index_count - c->facade_count);

    // Streets lie in the ground's plane. A polygon offset would let them win the depth test
    // but shifts their depth by metres at grazing angles, so the stencil decides instead: the
    // streets mark the pixels they cover, and the ground fills only the others. Both keep
    // their true depth, which the depth read-back and sim/'s ray casts must agree on.
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_ALWAYS, 1, 0xFF);
    glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
    drawRange(mesh.streets.first_index, mesh.streets.index_count);
    glStencilFunc(GL_NOTEQUAL, 1, 0xFF);
    glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
    drawRange(mesh.ground.first_index, mesh.ground.index_count);
    glDisable(GL_STENCIL_TEST);

    // The sky where nothing was drawn.
    const worlds::Camera::Axes axes = camera.axes(pose);
    const double tx = camera.width() / (2 * camera.fx()), ty = camera.height() / (2 * camera.fy());
    glDisable(GL_CULL_FACE);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    glUseProgram(sky_program);
    setVec3(ku.forward, axes.forward);
    setVec3(ku.right, tx * axes.right);
    setVec3(ku.up, -ty * axes.up);  // clip y is negated, see above
    setVec3(ku.haze, kHaze);
    setVec3(ku.zenith, kZenith);
    setVec3(ku.far_ground, kFarGround);
    glBindVertexArray(sky_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDepthMask(GL_TRUE);
  }

  static void drawRange(std::uint32_t first, std::uint32_t count) {
    if (count == 0) return;
    glDrawElements(
        GL_TRIANGLES, static_cast<GLsizei>(count), GL_UNSIGNED_INT,
        reinterpret_cast<void*>(static_cast<std::size_t>(first) * sizeof(std::uint32_t)));
  }

  void readRgb(cv::Mat& rgb) {
    rgb.create(fb_height, fb_width, CV_8UC3);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glPixelStorei(GL_PACK_ROW_LENGTH, static_cast<GLint>(rgb.step[0] / 3));
    glReadPixels(0, 0, fb_width, fb_height, GL_RGB, GL_UNSIGNED_BYTE, rgb.data);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  }

  void readDepth(cv::Mat& depth, double max_range) {
    depth.create(fb_height, fb_width, CV_32F);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, fb_width, fb_height, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data);
    const float range = static_cast<float>(max_range);
    const double n = last_near, f = last_far;
    for (int r = 0; r < depth.rows; ++r) {
      float* row = depth.ptr<float>(r);
      for (int c = 0; c < depth.cols; ++c) {
        const double z = depthFromGl(row[c], n, f);
        row[c] = z < max_range ? static_cast<float>(z) : range;
      }
    }
  }

  ~Impl() {
    if (fbo) glDeleteFramebuffers(1, &fbo);
    if (color_rb) glDeleteRenderbuffers(1, &color_rb);
    if (depth_rb) glDeleteRenderbuffers(1, &depth_rb);
    if (vbo) glDeleteBuffers(1, &vbo);
    if (ebo) glDeleteBuffers(1, &ebo);
    if (vao) glDeleteVertexArrays(1, &vao);
    if (sky_vao) glDeleteVertexArrays(1, &sky_vao);
    if (facade_program) glDeleteProgram(facade_program);
    if (plain_program) glDeleteProgram(plain_program);
    if (sky_program) glDeleteProgram(sky_program);
  }
};

SceneRenderer::SceneRenderer(const worlds::World& world, const SceneRendererConfig& config)
    : impl_(std::make_unique<Impl>()) {
  if (!glGetString(GL_VERSION)) {
    throw Error("render: no GL context is current on this thread (make a render::GlContext first)");
  }
  const auto t0 = std::chrono::steady_clock::now();
  impl_->config = config;
  impl_->bounds = world.bounds;
  impl_->mesh = buildSceneMesh(world, config.mesh);
  impl_->triangles = impl_->mesh.triangleCount();
  impl_->upload();
  glFinish();
  impl_->mesh.vertices = {};
  impl_->mesh.indices = {};
  impl_->upload_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

SceneRenderer::~SceneRenderer() = default;

void SceneRenderer::render(const worlds::Camera& camera, const worlds::Pose& pose, cv::Mat& rgb,
                           cv::Mat* depth) {
  impl_->draw(camera, pose);
  impl_->readRgb(rgb);
  if (depth) impl_->readDepth(*depth, camera.config().max_range);
}

Frame SceneRenderer::render(const worlds::Camera& camera, const worlds::Pose& pose,
                            bool with_depth) {
  Frame frame;
  render(camera, pose, frame.rgb, with_depth ? &frame.depth : nullptr);
  return frame;
}

void SceneRenderer::drawOnly(const worlds::Camera& camera, const worlds::Pose& pose) {
  impl_->draw(camera, pose);
  glFinish();
}

std::size_t SceneRenderer::triangleCount() const {
  return impl_->triangles;
}
double SceneRenderer::uploadMs() const {
  return impl_->upload_ms;
}
int SceneRenderer::lastChunksDrawn() const {
  return impl_->chunks_drawn;
}
int SceneRenderer::chunkCount() const {
  return static_cast<int>(impl_->mesh.building_chunks.size());
}

}  // namespace fsd::render
