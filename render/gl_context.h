// The off-screen OpenGL context the renderer draws in: OSMesa (llvmpipe) today, behind this small
// interface because Mesa 25.1 removes OSMesa and a surfaceless EGL context must be able to take
// its place without touching the renderer. No GL header here.
//
// Threads: a context is current on the thread that created it, and only there. Give each thread
// that renders its own GlContext (and its own SceneRenderer); never share one between threads.
// The context renders into framebuffer objects of its user, so it owns no image of its own.
#pragma once

#include <memory>
#include <string>

namespace fsd::render {

class GlContext {
 public:
  struct Config {
    // A core profile of at least this version (GLSL 330 needs 3.3).
    int major = 3;
    int minor = 3;
  };

  // Creates a context and makes it current on the calling thread. Throws fsd::Error when no
  // context of the requested version can be made.
  static std::unique_ptr<GlContext> create(const Config& config);
  static std::unique_ptr<GlContext> create() { return create(Config{}); }

  virtual ~GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Makes the context current again on the calling thread (the thread that created it).
  virtual void makeCurrent() = 0;
  // GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)", "4.5 (Core Profile)".
  virtual std::string rendererString() const = 0;
  virtual std::string versionString() const = 0;
  // "osmesa" today; names the back end in messages and bench parameters.
  virtual std::string backend() const = 0;

 protected:
  GlContext() = default;
};

// The number of threads llvmpipe rasterises with: LP_NUM_THREADS when set (read once, when the
// first context is made), else the number of cores.
int llvmpipeThreads();

}  // namespace fsd::render
