#pragma once
// Programs from the embedded shader files (render/shaders/), variants chosen by #defines
// prepended at compile time, as magnum's shader library does; then bindings.h (the binding
// points C++ and GLSL share) and common.glsl.

#include <string>
#include <string_view>
#include <vector>

#include "gl/gl_objects.hpp"

namespace echoslice::render::detail {

std::string_view shader_source(std::string_view name);  // embedded_shaders.cpp (generated)

struct ShaderStage {
  GLenum type;            // GL_VERTEX_SHADER, GL_GEOMETRY_SHADER, GL_FRAGMENT_SHADER
  std::string_view file;  // e.g. "slice.geom"
};

// Compiles and links; throws std::runtime_error with the GL info log, naming the file, on
// failure (a programming error in a shipped shader, caught by the GL tests).
GLProgram build_program(const std::vector<ShaderStage>& stages,
                        const std::vector<std::string>& defines = {});

// A built program's uniform locations, looked up once, when the program is built, and kept in
// the pass's program struct (as magnum's typed shaders keep theirs): no lookup by name per
// frame.
class UniformLocations {
 public:
  explicit UniformLocations(GLuint program) : program_(program) {}
  // Asserts that the uniform is active: one the program's output depends on.
  GLint required(const char* name) const;
  // −1 where the variant leaves the uniform out or the compiler drops it as unused; glUniform*
  // ignores location −1.
  GLint optional(const char* name) const;

 private:
  GLuint program_;
};

}  // namespace echoslice::render::detail
