# viewer: echoslice-view (issue 9), the window on the pipeline. Its interaction and backends
# are GL-free; the window, the frame display and the panel's drawing come from render.
pkg_check_modules(imgui_viewer REQUIRED IMPORTED_TARGET imgui)
add_library(echoslice_viewer
  src/interaction.cpp
  src/local_backend.cpp
  src/remote_backend.cpp
  src/viewer_script.cpp
)
add_library(echoslice::viewer ALIAS echoslice_viewer)
target_include_directories(echoslice_viewer PUBLIC include)
target_link_libraries(echoslice_viewer
  PUBLIC echoslice::daemon echoslice::render
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json spdlog::spdlog Boost::headers Threads::Threads)
echoslice_target_defaults(echoslice_viewer)

add_executable(echoslice-view src/echoslice_view_main.cpp)
target_link_libraries(echoslice-view PRIVATE echoslice::viewer PkgConfig::imgui_viewer CLI11::CLI11
  fmt::fmt nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(echoslice-view PRIVATE ECHOSLICE_VERSION="${PROJECT_VERSION}")
echoslice_target_defaults(echoslice-view)
install(TARGETS echoslice-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
