# render/core: what a frame is made of, without GL (see ../CMakeLists.txt). Its own include
# root, so that a module linking only the core cannot include the renderer's headers.
add_library(echoslice_render_core
  src/camera.cpp
  src/transfer_function.cpp
  src/occlusion_kernel.cpp
  src/cielab.cpp
  src/shadow_transfer.cpp
  src/outline_bands.cpp
  src/measures.cpp
  src/window_input.cpp
  src/frame_plan.cpp
  src/framing.cpp
  src/camera_follow.cpp
  src/view_defaults.cpp
  src/frame_quality.cpp
)
add_library(echoslice::render_core ALIAS echoslice_render_core)
target_include_directories(echoslice_render_core PUBLIC include PRIVATE src)
target_link_libraries(echoslice_render_core
  PUBLIC echoslice::reconstruction echoslice::io_core glm::glm
  PRIVATE fmt::fmt PkgConfig::OpenImageIO)
echoslice_target_defaults(echoslice_render_core)

# The transfer-function presets are config/transfer/*.toml, embedded: a preset is named (on
# the command line, in the configuration, over the control API), never looked up on disk.
include(EmbedTextFiles)
file(GLOB transfer_presets CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/transfer/*.toml)
echoslice_embed_text_files(echoslice_render_core FUNCTION transfer_preset_text
  NAMESPACE echoslice::render::detail FILES ${transfer_presets})
