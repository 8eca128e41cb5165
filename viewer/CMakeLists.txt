# viewer: echoslice-view (issue 9), the window on the pipeline. Two libraries beneath it:
# echoslice::viewer, GL-free — the interaction (input → control commands), the scripts and the
# remote backend (a daemon's frame stream and control API; their messages parsed by
# echoslice::client); echoslice::viewer_local, the pipeline in process (echoslice::daemon,
# which renders). The window, the frame display and the panel's drawing come from
# echoslice::render_window.
pkg_check_modules(imgui_viewer REQUIRED IMPORTED_TARGET imgui)
add_library(echoslice_viewer
  src/interaction.cpp
  src/remote_backend.cpp
  src/viewer_script.cpp
)
add_library(echoslice::viewer ALIAS echoslice_viewer)
target_include_directories(echoslice_viewer PUBLIC include)
target_link_libraries(echoslice_viewer
  PUBLIC echoslice::daemon_core echoslice::render_core
  PRIVATE echoslice::client fmt::fmt nlohmann_json::nlohmann_json spdlog::spdlog Boost::headers
          Threads::Threads)
echoslice_target_defaults(echoslice_viewer)

add_library(echoslice_viewer_local src/local_backend.cpp)
add_library(echoslice::viewer_local ALIAS echoslice_viewer_local)
target_include_directories(echoslice_viewer_local PUBLIC include)
target_link_libraries(echoslice_viewer_local
  PUBLIC echoslice::viewer echoslice::daemon
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
echoslice_target_defaults(echoslice_viewer_local)

add_executable(echoslice-view src/echoslice_view_main.cpp)
target_link_libraries(echoslice-view PRIVATE echoslice::viewer_local echoslice::render_window
  PkgConfig::imgui_viewer CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(echoslice-view PRIVATE ECHOSLICE_VERSION="${PROJECT_VERSION}")
echoslice_target_defaults(echoslice-view)
install(TARGETS echoslice-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
