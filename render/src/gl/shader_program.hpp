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

}  // namespace echoslice::render::detail
