# render/window: an OpenGL 4.5 window through GLFW, the frame presenter, and the viewer's
# control panel — Dear ImGui with its GLFW and OpenGL 3 backends, all in Debian's static
# libimgui.a. Built on the renderer's GL helpers (../src/gl), private to render.
find_package(glfw3 REQUIRED)
pkg_check_modules(imgui REQUIRED IMPORTED_TARGET imgui)
add_library(echoslice_render_window
  src/window_context.cpp
  src/frame_presenter.cpp
  src/window_ui.cpp
)
add_library(echoslice::render_window ALIAS echoslice_render_window)
target_include_directories(echoslice_render_window PUBLIC include PRIVATE ../src)
target_link_libraries(echoslice_render_window
  PUBLIC echoslice::render_core echoslice::io_core
  PRIVATE echoslice::render PkgConfig::epoxy glfw PkgConfig::imgui fmt::fmt spdlog::spdlog)
echoslice_target_defaults(echoslice_render_window)
