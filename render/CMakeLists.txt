# render: GL contexts (EGL headless, GLFW window), GL resources, shaders, passes. The only
# module that includes GL headers. Sources arrive with the renderer issue (#3).
add_library(echoslice_render INTERFACE)
add_library(echoslice::render ALIAS echoslice_render)
target_link_libraries(echoslice_render INTERFACE echoslice::reconstruction)
