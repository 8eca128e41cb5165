#include "gl/shader_program.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render::detail {

namespace {

std::string info_log(GLuint object, bool program) {
  GLint length = 0;
  program ? glGetProgramiv(object, GL_INFO_LOG_LENGTH, &length)
          : glGetShaderiv(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  program ? glGetProgramInfoLog(object, length, nullptr, log.data())
          : glGetShaderInfoLog(object, length, nullptr, log.data());
  return log;
}

}  // namespace

GLProgram build_program(const std::vector<ShaderStage>& stages,
                        const std::vector<std::string>& defines) {
  GLProgram program(glCreateProgram());
  std::vector<GLuint> shaders;
  for (const ShaderStage& stage : stages) {
    const std::string_view body = shader_source(stage.file);
    if (body.empty()) throw std::runtime_error(fmt::format("no embedded shader {}", stage.file));
    std::string source = "#version 450 core\n";
    for (const std::string& define : defines) source += "#define " + define + "\n";
    // Shared declarations come first: the binding points C++ shares (bindings.h), then
    // common.glsl; #line keeps the file's own line numbers in logs.
    source += std::string(shader_source("bindings.h"));
    source += "\n";
    source += std::string(shader_source("common.glsl"));
    source += "\n#line 1\n";
    source += body;
    const GLuint shader = glCreateShader(stage.type);
    const char* text = source.c_str();
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    GLint ok = GL_FALSE;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
      const std::string log = info_log(shader, false);
      glDeleteShader(shader);
      for (GLuint s : shaders) glDeleteShader(s);
      throw std::runtime_error(
          fmt::format("render/shaders/{}: does not compile:\n{}", stage.file, log));
    }
    glAttachShader(program.get(), shader);
    shaders.push_back(shader);
  }
  glLinkProgram(program.get());
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = GL_FALSE;
  glGetProgramiv(program.get(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    throw std::runtime_error(fmt::format("program {}…: does not link:\n{}", stages.front().file,
                                         info_log(program.get(), true)));
  }
  return program;
}

GLint UniformLocations::required(const char* name) const {
  const GLint location = glGetUniformLocation(program_, name);
  ECHOSLICE_ASSERT(location >= 0,
                   fmt::format("the program has the active uniform {}", name).c_str());
  return location;
}

GLint UniformLocations::optional(const char* name) const {
  return glGetUniformLocation(program_, name);
}

}  // namespace echoslice::render::detail
