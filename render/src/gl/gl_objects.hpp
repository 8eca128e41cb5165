#pragma once
// Move-only owners of GL object names. Only the render thread creates or destroys them.

#include <utility>

#include <epoxy/gl.h>

namespace echoslice::render::detail {

template <void (*Delete)(GLuint)>
class GLName {
 public:
  GLName() = default;
  explicit GLName(GLuint name) : name_(name) {}
  ~GLName() { reset(); }
  GLName(GLName&& other) noexcept : name_(std::exchange(other.name_, 0)) {}
  GLName& operator=(GLName&& other) noexcept {
    if (this != &other) {
      reset();
      name_ = std::exchange(other.name_, 0);
    }
    return *this;
  }
  GLName(const GLName&) = delete;
  GLName& operator=(const GLName&) = delete;

  GLuint get() const { return name_; }
  explicit operator bool() const { return name_ != 0; }
  void reset() {
    if (name_ != 0) Delete(name_);
    name_ = 0;
  }

 private:
  GLuint name_ = 0;
};

inline void delete_texture(GLuint name) { glDeleteTextures(1, &name); }
inline void delete_buffer(GLuint name) { glDeleteBuffers(1, &name); }
inline void delete_framebuffer(GLuint name) { glDeleteFramebuffers(1, &name); }
inline void delete_vertex_array(GLuint name) { glDeleteVertexArrays(1, &name); }
inline void delete_program(GLuint name) { glDeleteProgram(name); }

using GLTexture = GLName<delete_texture>;
using GLBuffer = GLName<delete_buffer>;
using GLFramebuffer = GLName<delete_framebuffer>;
using GLVertexArray = GLName<delete_vertex_array>;
using GLProgram = GLName<delete_program>;

inline GLTexture create_texture(GLenum target) {
  GLuint name = 0;
  glCreateTextures(target, 1, &name);
  return GLTexture(name);
}
inline GLBuffer create_buffer() {
  GLuint name = 0;
  glCreateBuffers(1, &name);
  return GLBuffer(name);
}
inline GLFramebuffer create_framebuffer() {
  GLuint name = 0;
  glCreateFramebuffers(1, &name);
  return GLFramebuffer(name);
}
inline GLVertexArray create_vertex_array() {
  GLuint name = 0;
  glCreateVertexArrays(1, &name);
  return GLVertexArray(name);
}

}  // namespace echoslice::render::detail
