# render: three libraries, GL only in the two that need it —
#   core/     (echoslice::render_core) what a frame is made of, GL-free: the camera, transfer
#             functions, shadow colours (CIELAB), the occlusion kernel, outline bands,
#             measures, the render settings, a window's input as values. The daemon's
#             configuration and controls, the viewer's interaction and the GL-free tests link
#             this alone.
#   src/      (echoslice::render) the GL renderer: the EGL headless context (context/), GL
#             objects, shaders, debug output and the asynchronous readback (gl/), the scan
#             store's textures and the volume renderer (volume/). Its public headers are
#             GL-free; GL headers only in src/.
#   window/   (echoslice::render_window) a GLFW window, the frame presenter and the Dear ImGui
#             panel: the viewer's; echosliced links none of it.
add_subdirectory(core)

find_package(PkgConfig REQUIRED)
pkg_check_modules(epoxy REQUIRED IMPORTED_TARGET epoxy)

set(shader_files
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/bindings.h
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/slice.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/slice.geom
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/slice.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fullscreen.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/composite.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/floor.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/floor.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/occlusion_blur.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/occlusion_accumulate.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/outline_dilate.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/outline_blur.frag
)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
string(REPLACE ";" "|" shader_list "${shader_files}")
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} "-DSHADERS=${shader_list}" -DOUTPUT=${embedded}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${shader_files} ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding shaders"
  VERBATIM)

# Every program in every variant through glslangValidator (cmake/validate_shaders.cmake): a
# shader that does not compile or link fails the build.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
set(shader_stamp ${CMAKE_CURRENT_BINARY_DIR}/shaders_validated.txt)
add_custom_command(OUTPUT ${shader_stamp}
  COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
          -DSHADER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/shaders
          -DOUTPUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/validated_shaders -DSTAMP=${shader_stamp}
          -P ${PROJECT_SOURCE_DIR}/cmake/validate_shaders.cmake
  DEPENDS ${shader_files} ${PROJECT_SOURCE_DIR}/cmake/validate_shaders.cmake
  COMMENT "Validating shaders with glslangValidator"
  VERBATIM)
add_custom_target(echoslice_shaders_validated DEPENDS ${shader_stamp})

add_library(echoslice_render
  src/context/headless_context.cpp
  src/gl/gl_debug.cpp
  src/gl/shader_program.cpp
  src/gl/async_readback.cpp
  src/volume/scan_store_gl.cpp
  src/volume/visible_set.cpp
  src/volume/outline_pass.cpp
  src/volume/shading_pass.cpp
  src/volume/slice_frame.cpp
  src/volume/slice_pass.cpp
  src/volume/composite_pass.cpp
  src/volume/volume_renderer.cpp
  ${embedded}
)
add_library(echoslice::render ALIAS echoslice_render)
# PRIVATE shaders: bindings.h, which the C++ and the shaders share.
target_include_directories(echoslice_render PUBLIC include PRIVATE src shaders)
target_link_libraries(echoslice_render
  PUBLIC echoslice::render_core echoslice::reconstruction echoslice::io_core glm::glm
  PRIVATE PkgConfig::epoxy fmt::fmt spdlog::spdlog PkgConfig::OpenImageIO)
echoslice_target_defaults(echoslice_render)
add_dependencies(echoslice_render echoslice_shaders_validated)

add_subdirectory(window)
