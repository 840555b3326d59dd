#pragma once

// An offscreen OpenGL context for MuJoCo's renderer, without a display: OSMesa (the default, Mesa's software
// rasteriser, self-contained) or EGL surfaceless (Mesa's llvmpipe through its DRI driver, or a GPU's EGL).
//
//   sim::GlContext gl(sim::GlBackend::kOsmesa);   // current on this thread from here on
//   ... mjr_makeContext(...), mjr_render(...) ...
//
// Why the libraries are loaded at run time (dlopen) and never linked: MuJoCo 2.2.2 links no GL itself; at
// mjr_makeContext its loader looks for eglGetProcAddress first, then OSMesaGetProcAddress, then GLX, among the
// libraries loaded in the process (google-deepmind/mujoco@2.2.2 src/render/glad/glad.c). A process with libEGL loaded
// and an OSMesa context current therefore fails ("gladLoadGL error"). Loading exactly one backend, RTLD_LOCAL, keeps
// the two apart, and the choice can be made at run time. One backend per process: asking for the other one after a
// first context is refused with a clear error.

#include <memory>
#include <string_view>

namespace tb::sim {

enum class GlBackend { kOsmesa, kEgl };

/// "osmesa" or "egl". @throws std::exception listing both for another name.
GlBackend ParseGlBackend(std::string_view name);
std::string_view ToString(GlBackend backend);

/// A current offscreen GL context. Not copyable or movable (it is current on the thread that made it).
class GlContext {
 public:
  /// Loads the backend's library if needed and makes a context current on this thread.
  /// @throws std::exception naming the library and the package to install if it cannot be loaded, the failing call
  ///         if no context can be created, or both backends if another one was loaded in this process before.
  explicit GlContext(GlBackend backend);
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  GlBackend backend() const { return backend_; }

  /// The backend's own context (defined in gl_context.cc only).
  struct Impl;

 private:
  GlBackend backend_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tb::sim
