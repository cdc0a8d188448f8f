// Compiling and linking GLSL programs (internal to tactus::render).
#pragma once

#include <epoxy/gl.h>

#include <string>

#include "tactus/core/result.hpp"
#include "tactus/render/shader_gen.hpp"
#include "tactus/render/target.hpp"

namespace tactus::render::detail {

inline void delete_program(std::uint32_t n) noexcept { glDeleteProgram(n); }

inline Result<GlName> compile_program(const ShaderSource& src) {
  auto compile = [](GLenum type, const std::string& text, std::string& log) -> GLuint {
    const GLuint sh = glCreateShader(type);
    const char* p = text.c_str();
    glShaderSource(sh, 1, &p, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (ok == 0) {
      char buf[2048] = {};
      glGetShaderInfoLog(sh, sizeof buf, nullptr, buf);
      log = buf;
      glDeleteShader(sh);
      return 0;
    }
    return sh;
  };
  std::string log;
  const GLuint vs = compile(GL_VERTEX_SHADER, src.vertex, log);
  if (vs == 0) return Error{"vertex shader does not compile: " + log};
  const GLuint fs = compile(GL_FRAGMENT_SHADER, src.fragment, log);
  if (fs == 0) {
    glDeleteShader(vs);
    return Error{"fragment shader does not compile: " + log};
  }
  GlName prog(glCreateProgram(), &delete_program);
  glAttachShader(prog.get(), vs);
  glAttachShader(prog.get(), fs);
  glLinkProgram(prog.get());
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(prog.get(), GL_LINK_STATUS, &ok);
  if (ok == 0) {
    char buf[2048] = {};
    glGetProgramInfoLog(prog.get(), sizeof buf, nullptr, buf);
    return Error{std::string("shader program does not link: ") + buf};
  }
  return prog;
}

}  // namespace tactus::render::detail
