#include "echoslice/render/headless_context.hpp"

#include <cstring>
#include <stdexcept>
#include <vector>

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <fmt/format.h>

#include "gl/gl_debug.hpp"

namespace echoslice::render {

struct HeadlessContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::string platform;

  ~Impl() {
    if (display != EGL_NO_DISPLAY) {
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
      eglTerminate(display);
    }
  }
};

namespace {

[[noreturn]] void fail(const char* step) {
  throw std::runtime_error(fmt::format("EGL: {} failed (error 0x{:04x})", step, eglGetError()));
}

bool has_client_extension(const char* name) {
  const char* extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  return extensions != nullptr && std::strstr(extensions, name) != nullptr;
}

}  // namespace

std::unique_ptr<HeadlessContext> HeadlessContext::create(const HeadlessContextOptions& options) {
  auto impl = std::make_unique<Impl>();
  if (has_client_extension("EGL_MESA_platform_surfaceless")) {
    impl->display =
        eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    impl->platform = "surfaceless";
  }
  if (impl->display == EGL_NO_DISPLAY && has_client_extension("EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (eglQueryDevicesEXT(16, devices, &count) && count > 0) {
      impl->display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[0], nullptr);
      impl->platform = "device";
    }
  }
  if (impl->display == EGL_NO_DISPLAY) {
    throw std::runtime_error(
        "EGL: no headless display (neither EGL_MESA_platform_surfaceless nor "
        "EGL_EXT_platform_device is available; install libegl-mesa0 and libgl1-mesa-dri)");
  }
  EGLint major = 0, minor = 0;
  if (!eglInitialize(impl->display, &major, &minor)) fail("eglInitialize");
  if (!eglBindAPI(EGL_OPENGL_API)) fail("eglBindAPI(EGL_OPENGL_API)");
  std::vector<EGLint> attributes{
      EGL_CONTEXT_MAJOR_VERSION,       4,
      EGL_CONTEXT_MINOR_VERSION,       5,
      EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT};
  if (options.debug_output) {
    attributes.push_back(EGL_CONTEXT_OPENGL_DEBUG);
    attributes.push_back(EGL_TRUE);
  }
  attributes.push_back(EGL_NONE);
  // No config and no surface: rendering goes to framebuffer objects only.
  impl->context =
      eglCreateContext(impl->display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes.data());
  if (impl->context == EGL_NO_CONTEXT) fail("eglCreateContext (OpenGL 4.5 core, no config)");
  if (!eglMakeCurrent(impl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl->context)) {
    fail("eglMakeCurrent (surfaceless)");
  }
  if (epoxy_gl_version() < 45) {
    throw std::runtime_error(fmt::format("EGL: the context is OpenGL {}.{}, 4.5 is needed",
                                         epoxy_gl_version() / 10, epoxy_gl_version() % 10));
  }
  if (options.debug_output) detail::install_debug_output();
  return std::unique_ptr<HeadlessContext>(new HeadlessContext(std::move(impl)));
}

HeadlessContext::HeadlessContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HeadlessContext::~HeadlessContext() = default;

void HeadlessContext::make_current() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context)) {
    fail("eglMakeCurrent");
  }
}

std::string HeadlessContext::platform() const { return impl_->platform; }
std::string HeadlessContext::renderer() const {
  return reinterpret_cast<const char*>(glGetString(GL_RENDERER));
}
std::string HeadlessContext::version() const {
  return reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

}  // namespace echoslice::render
