# render: GL contexts (EGL headless, GLFW window), GL resources, shaders, passes. The only
# module that includes GL headers — and only in src/: its public headers are GL-free.
find_package(PkgConfig REQUIRED)
pkg_check_modules(epoxy REQUIRED IMPORTED_TARGET epoxy)
find_package(glfw3 REQUIRED)

set(shader_files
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
  src/camera.cpp
  src/transfer_function.cpp
  src/toml_document.cpp
  src/occlusion_kernel.cpp
  src/cielab.cpp
  src/shadow_transfer.cpp
  src/outline_bands.cpp
  src/measures.cpp
  src/headless_context.cpp
  src/window_context.cpp
  src/frame_presenter.cpp
  src/gl_debug.cpp
  src/shader_program.cpp
  src/scan_store_gl.cpp
  src/volume_renderer.cpp
  src/async_readback.cpp
  ${embedded}
)
add_library(echoslice::render ALIAS echoslice_render)
target_include_directories(echoslice_render PUBLIC include PRIVATE src)
target_link_libraries(echoslice_render
  PUBLIC echoslice::reconstruction echoslice::io_core glm::glm
  PRIVATE PkgConfig::epoxy glfw fmt::fmt spdlog::spdlog tomlplusplus::tomlplusplus
          PkgConfig::OpenImageIO)
echoslice_target_defaults(echoslice_render)
add_dependencies(echoslice_render echoslice_shaders_validated)

# The viewer's control panel (issue 9): Dear ImGui with its GLFW and OpenGL 3 backends, all in
# Debian's static libimgui.a.
pkg_check_modules(imgui REQUIRED IMPORTED_TARGET imgui)
target_sources(echoslice_render PRIVATE src/window_ui.cpp)
target_link_libraries(echoslice_render PRIVATE PkgConfig::imgui)
