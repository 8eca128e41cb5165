#include "gl/gl_debug.hpp"

#include <epoxy/gl.h>
#include <spdlog/spdlog.h>

namespace echoslice::render::detail {

namespace {

void GLAPIENTRY on_message(GLenum /*source*/, GLenum type, GLuint id, GLenum severity,
                           GLsizei length, const GLchar* message, const void* /*user*/) {
  const std::string_view text(message, static_cast<std::size_t>(length));
  if (severity == GL_DEBUG_SEVERITY_HIGH || type == GL_DEBUG_TYPE_ERROR) {
    spdlog::error("GL [{}]: {}", id, text);
  } else if (severity == GL_DEBUG_SEVERITY_MEDIUM) {
    spdlog::warn("GL [{}]: {}", id, text);
  } else {
    spdlog::debug("GL [{}]: {}", id, text);
  }
}

}  // namespace

void install_debug_output() {
  if (!epoxy_has_gl_extension("GL_KHR_debug") && epoxy_gl_version() < 43) return;
  glEnable(GL_DEBUG_OUTPUT);
  glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
  glDebugMessageCallback(on_message, nullptr);
}

}  // namespace echoslice::render::detail
