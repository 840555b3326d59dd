#include "sim/render/gl_context.h"

#include <dlfcn.h>

// Types and constants only: every function is called through a pointer from dlsym (see gl_context.h).
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "retarget/core/error.h"

namespace tb::sim {
namespace {

constexpr const char* kOsmesaLibrary = "libOSMesa.so.8";
constexpr const char* kEglLibrary = "libEGL.so.1";

// The backend loaded in this process, and its library handle (kept open for the process's lifetime: MuJoCo's
// renderer holds function pointers into it).
std::mutex g_loaded_mutex;
std::optional<GlBackend> g_loaded_backend;
void* g_library = nullptr;

void* LoadBackendLibrary(GlBackend backend) {
  const std::lock_guard<std::mutex> lock(g_loaded_mutex);
  if (g_loaded_backend.has_value()) {
    TB_THROW_UNLESS(*g_loaded_backend == backend, "GlContext: this process already renders with ",
                    ToString(*g_loaded_backend), "; ", ToString(backend),
                    " cannot be loaded beside it (MuJoCo would pick the wrong one); use one backend per process");
    return g_library;
  }
  const char* name = backend == GlBackend::kOsmesa ? kOsmesaLibrary : kEglLibrary;
  void* library = ::dlopen(name, RTLD_NOW | RTLD_LOCAL);
  if (library == nullptr) {
    const char* error = ::dlerror();
    TB_THROW("GlContext: cannot load ", name, " for ", ToString(backend), ": ", error != nullptr ? error : "unknown",
             backend == GlBackend::kOsmesa ? " (install libosmesa6)" : " (install libegl1 and libgl1-mesa-dri)");
  }
  g_loaded_backend = backend;
  g_library = library;
  return library;
}

template <typename Function>
Function Symbol(void* library, const char* name) {
  void* address = ::dlsym(library, name);
  TB_THROW_UNLESS(address != nullptr, "GlContext: the GL library has no ", name);
  return reinterpret_cast<Function>(address);
}

// The default framebuffer OSMesa renders into must exist, though MuJoCo draws into its own offscreen buffer: a
// 1x1 one does.
constexpr int kOsmesaBufferSide = 1;

}  // namespace

// Under AddressSanitizer: Mesa keeps a few hundred bytes per process for its contexts and its JIT (llvmpipe), freed
// only at exit by the OS. LeakSanitizer reads this hook from the binary; the suppressions name only Mesa's
// libraries, so a leak of ours is still reported.
#if defined(__SANITIZE_ADDRESS__)
// Quietly: the suppression statistics would add lines to stderr, where every error is one line.
extern "C" const char* __lsan_default_options() { return "print_suppressions=0"; }
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\nleak:libEGL_mesa.so\nleak:libgallium\nleak:swrast_dri.so\nleak:libLLVM\n"
         "leak:libglapi.so\n";
}
#endif

GlBackend ParseGlBackend(std::string_view name) {
  if (name == "osmesa") return GlBackend::kOsmesa;
  if (name == "egl") return GlBackend::kEgl;
  TB_THROW("GL backend must be one of [osmesa, egl], got '", name, "'");
}

std::string_view ToString(GlBackend backend) { return backend == GlBackend::kOsmesa ? "osmesa" : "egl"; }

struct GlContext::Impl {
  virtual ~Impl() = default;
};

namespace {

struct OsmesaContext final : GlContext::Impl {
  using CreateContextExt = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
  using MakeCurrent = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
  using DestroyContext = void (*)(OSMesaContext);

  explicit OsmesaContext(void* library)
      : destroy(Symbol<DestroyContext>(library, "OSMesaDestroyContext")), buffer(4 * kOsmesaBufferSide) {
    const auto create = Symbol<CreateContextExt>(library, "OSMesaCreateContextExt");
    const auto make_current = Symbol<MakeCurrent>(library, "OSMesaMakeCurrent");
    context = create(OSMESA_RGBA, /*depthBits=*/24, /*stencilBits=*/8, /*accumBits=*/0, nullptr);
    TB_THROW_UNLESS(context != nullptr, "GlContext: OSMesaCreateContextExt failed (RGBA, depth 24, stencil 8)");
    if (!make_current(context, buffer.data(), GL_UNSIGNED_BYTE, kOsmesaBufferSide, kOsmesaBufferSide)) {
      destroy(context);
      TB_THROW("GlContext: OSMesaMakeCurrent failed");
    }
  }
  ~OsmesaContext() override { destroy(context); }

  DestroyContext destroy;
  std::vector<std::uint8_t> buffer;
  OSMesaContext context = nullptr;
};

struct EglContext final : GlContext::Impl {
  using GetProcAddress = void* (*)(const char*);
  using Initialize = EGLBoolean (*)(EGLDisplay, EGLint*, EGLint*);
  using ChooseConfig = EGLBoolean (*)(EGLDisplay, const EGLint*, EGLConfig*, EGLint, EGLint*);
  using BindApi = EGLBoolean (*)(EGLenum);
  using CreateContext = EGLContext (*)(EGLDisplay, EGLConfig, EGLContext, const EGLint*);
  using MakeCurrent = EGLBoolean (*)(EGLDisplay, EGLSurface, EGLSurface, EGLContext);
  using DestroyContext = EGLBoolean (*)(EGLDisplay, EGLContext);
  using Terminate = EGLBoolean (*)(EGLDisplay);
  using GetError = EGLint (*)();

  explicit EglContext(void* library)
      : make_current(Symbol<MakeCurrent>(library, "eglMakeCurrent")),
        destroy(Symbol<DestroyContext>(library, "eglDestroyContext")),
        terminate(Symbol<Terminate>(library, "eglTerminate")) {
    const auto get_proc = Symbol<GetProcAddress>(library, "eglGetProcAddress");
    const auto get_error = Symbol<GetError>(library, "eglGetError");
    const auto fail = [&](const char* call) {
      TB_THROW("GlContext: ", call, " failed (EGL error 0x", std::hex, get_error(), ")",
               " (EGL surfaceless needs Mesa's DRI drivers: libgl1-mesa-dri)");
    };
    const auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(get_proc("eglGetPlatformDisplayEXT"));
    TB_THROW_UNLESS(get_platform_display != nullptr, "GlContext: EGL has no eglGetPlatformDisplayEXT");
    display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) fail("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)");
    EGLint major = 0, minor = 0;
    if (!Symbol<Initialize>(library, "eglInitialize")(display, &major, &minor)) fail("eglInitialize");
    // EGL_SURFACE_TYPE must be given: the default (a window) matches no config without a display.
    const EGLint attributes[] = {EGL_RED_SIZE,     8, EGL_GREEN_SIZE,      8,
                                 EGL_BLUE_SIZE,    8, EGL_ALPHA_SIZE,      8,
                                 EGL_DEPTH_SIZE,   24, EGL_STENCIL_SIZE,   8,
                                 EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                                 EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!Symbol<ChooseConfig>(library, "eglChooseConfig")(display, attributes, &config, 1, &count) || count < 1) {
      terminate(display);
      fail("eglChooseConfig (RGBA8, depth 24, stencil 8, desktop GL, pbuffer)");
    }
    if (!Symbol<BindApi>(library, "eglBindAPI")(EGL_OPENGL_API)) {
      terminate(display);
      fail("eglBindAPI(EGL_OPENGL_API)");
    }
    context = Symbol<CreateContext>(library, "eglCreateContext")(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT) {
      terminate(display);
      fail("eglCreateContext");
    }
    if (!make_current(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      destroy(display, context);
      terminate(display);
      fail("eglMakeCurrent");
    }
  }
  ~EglContext() override {
    make_current(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    destroy(display, context);
    terminate(display);
  }

  MakeCurrent make_current;
  DestroyContext destroy;
  Terminate terminate;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

}  // namespace

GlContext::GlContext(GlBackend backend) : backend_(backend) {
  void* library = LoadBackendLibrary(backend);
  if (backend == GlBackend::kOsmesa) {
    impl_ = std::make_unique<OsmesaContext>(library);
  } else {
    impl_ = std::make_unique<EglContext>(library);
  }
}

GlContext::~GlContext() = default;

}  // namespace tb::sim
