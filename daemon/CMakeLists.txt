# daemon: echosliced, the live service, and the library beneath it —
#   config/    configuration files, `--set` overrides, what a reload may change
#   control/   the control API's commands on the render settings
#   pipeline/  sources → queue → render thread → latest frame; status; process limits
#   serve/     HTTP (MJPEG, PNG, WebSocket, the browser viewer) and the raw frame stream
# echoslice (cli/) and echoslice-view (viewer/) link the library too.
# Two libraries. echoslice::daemon_core is everything but the live pipeline and is GL-free:
# the configuration, the controls, the status and its formats, the latest-frame slot and the
# servers that read it — their tests and the remote viewer link it alone. echoslice::daemon
# adds the pipeline: sources, the render thread (GL, through echoslice::render), process limits.
pkg_check_modules(turbojpeg REQUIRED IMPORTED_TARGET libturbojpeg)
# H.264 video (serve/video/): GStreamer's appsrc/appsink, x264enc, hlssink2 and its RTSP server.
pkg_check_modules(gstreamer REQUIRED IMPORTED_TARGET gstreamer-1.0 gstreamer-app-1.0
                  gstreamer-video-1.0 gstreamer-rtsp-server-1.0)
add_library(echoslice_daemon_core
  src/config/config_value.cpp
  src/config/render_keys.cpp
  src/config/daemon_keys.cpp
  src/config/render_config.cpp
  src/config/config_changes.cpp
  src/config/daemon_config.cpp
  src/control/controls.cpp
  src/pipeline/latest_frame.cpp
  src/pipeline/daemon_status.cpp
  src/pipeline/school_json.cpp
  src/pipeline/quality_json.cpp
  # JPEG through TurboJPEG (libjpeg-turbo), PNG through OpenImageIO; HTTP and WebSocket through
  # Boost.Beast, the raw frame stream through Boost.Asio (both header-only).
  src/serve/frame_encoder.cpp
  src/serve/encoded_frames.cpp
  src/serve/http_server.cpp
  src/serve/http/http_session.cpp
  src/serve/http/http_session_mjpeg.cpp
  src/serve/http/websocket_session.cpp
  src/serve/frame_stream_protocol.cpp
  src/serve/frame_stream_server.cpp
  src/serve/web_assets.cpp
  src/serve/video/h264_sei.cpp
  src/serve/video/video_metadata.cpp
  src/serve/video/gst_support.cpp
  src/serve/video/rtsp_video_server.cpp
  src/serve/video/video_streamer.cpp
)
add_library(echoslice::daemon_core ALIAS echoslice_daemon_core)
target_include_directories(echoslice_daemon_core PUBLIC include PRIVATE src)
target_link_libraries(echoslice_daemon_core
  PUBLIC echoslice::io echoslice::render_core echoslice::filter nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt tomlplusplus::tomlplusplus Boost::headers
          spdlog::spdlog Threads::Threads PkgConfig::turbojpeg PkgConfig::OpenImageIO
          PkgConfig::gstreamer)
echoslice_target_defaults(echoslice_daemon_core)

add_library(echoslice_daemon
  src/pipeline/descriptor_budget.cpp
  src/pipeline/source_factory.cpp
  src/pipeline/live_daemon.cpp
  src/pipeline/servers.cpp
  src/pipeline/render_worker.cpp
  src/pipeline/frame_file_writer.cpp
  src/pipeline/status_counters.cpp
  src/pipeline/allocator_tuning.cpp
  src/pipeline/crash_report.cpp
)
add_library(echoslice::daemon ALIAS echoslice_daemon)
target_include_directories(echoslice_daemon PUBLIC include PRIVATE src)
target_link_libraries(echoslice_daemon
  PUBLIC echoslice::daemon_core echoslice::io echoslice::render echoslice::filter
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json Boost::headers spdlog::spdlog Threads::Threads)
echoslice_target_defaults(echoslice_daemon)

# The browser viewer (GET /): daemon/web/ embedded at build time, as the presets are.
set(web_files
  ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.html
  ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.js
  ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.css
)
include(EmbedTextFiles)
echoslice_embed_text_files(echoslice_daemon_core FUNCTION web_file FILES ${web_files})

add_executable(echosliced src/echosliced_main.cpp)
target_link_libraries(echosliced PRIVATE echoslice::daemon CLI11::CLI11 fmt::fmt spdlog::spdlog)
target_compile_definitions(echosliced PRIVATE ECHOSLICE_VERSION="${PROJECT_VERSION}")
echoslice_target_defaults(echosliced)

# `cmake --install build`: the service, the shipped configuration and the systemd unit.
install(TARGETS echosliced RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/echoslice/config
        PATTERN "echosliced.service" EXCLUDE)
install(FILES ${PROJECT_SOURCE_DIR}/config/echosliced.service
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/systemd/system)
