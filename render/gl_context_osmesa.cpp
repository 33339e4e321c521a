// OSMesa implementation of GlContext. Only this file and the renderer's .cpp files include GL
// headers; link OSMesa alone (see render/CMakeLists.txt for why not libGL).
#include <GL/osmesa.h>

#include <cstdlib>
#include <thread>
#include <vector>

#include "core/error.h"
#include "render/gl_context.h"

namespace fsd::render {
namespace {

class OsmesaContext final : public GlContext {
 public:
  explicit OsmesaContext(const Config& config) {
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           config.major,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           config.minor,
                           0};
    context_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!context_) {
      throw Error("OSMesa: cannot create a " + std::to_string(config.major) + "." +
                  std::to_string(config.minor) + " core profile context");
    }
    makeCurrent();
  }

  ~OsmesaContext() override {
    if (context_) OSMesaDestroyContext(context_);
  }

  void makeCurrent() override {
    // Cheap when nothing changes: an environment asks before every frame, since another one on
    // the same thread (an evaluation keeps one per world) may have made its own context current.
    if (OSMesaGetCurrentContext() == context_) return;
    // OSMesa needs a colour buffer to bind; the renderer draws into its own framebuffer
    // objects, so a single pixel is enough.
    if (!OSMesaMakeCurrent(context_, pixel_, GL_UNSIGNED_BYTE, 1, 1)) {
      throw Error("OSMesa: cannot make the context current");
    }
  }

  std::string rendererString() const override { return glString(GL_RENDERER); }
  std::string versionString() const override { return glString(GL_VERSION); }
  std::string backend() const override { return "osmesa"; }

 private:
  static std::string glString(GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? reinterpret_cast<const char*>(s) : "";
  }

  OSMesaContext context_ = nullptr;
  unsigned char pixel_[4] = {0, 0, 0, 0};
};

}  // namespace

std::unique_ptr<GlContext> GlContext::create(const Config& config) {
  return std::make_unique<OsmesaContext>(config);
}

int llvmpipeThreads() {
  if (const char* env = std::getenv("LP_NUM_THREADS")) {
    char* end = nullptr;
    const long n = std::strtol(env, &end, 10);
    if (end != env && n >= 0) return static_cast<int>(n);
  }
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

}  // namespace fsd::render
