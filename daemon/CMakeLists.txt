# daemon: the commands, configuration, wiring and (later) control and streaming endpoints,
# and the executables' mains.
add_library(echoslice_daemon
  src/progress.cpp
  src/synth_command.cpp
  src/info_command.cpp
  src/render_command.cpp
  src/convert_command.cpp
  src/send_command.cpp
  src/bench_command.cpp
  src/bench_ingest_command.cpp
  src/render_config.cpp
  src/config_changes.cpp
  src/daemon_config.cpp
  src/descriptor_budget.cpp
  src/source_factory.cpp
  src/latest_frame.cpp
  src/daemon_status.cpp
  src/live_daemon.cpp
  src/allocator_tuning.cpp
)
add_library(echoslice::daemon ALIAS echoslice_daemon)
target_include_directories(echoslice_daemon PUBLIC include)
target_link_libraries(echoslice_daemon
  PUBLIC echoslice::io echoslice::render
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus Boost::headers
          spdlog::spdlog Threads::Threads)
echoslice_target_defaults(echoslice_daemon)
# Speckle filtering of recordings and its benchmark (issue 11).
target_sources(echoslice_daemon PRIVATE src/filter_command.cpp src/bench_filter_command.cpp)
target_link_libraries(echoslice_daemon PUBLIC echoslice::filter)

add_executable(echoslice src/echoslice_main.cpp)
target_link_libraries(echoslice PRIVATE echoslice::daemon CLI11::CLI11 fmt::fmt)
target_compile_definitions(echoslice PRIVATE ECHOSLICE_VERSION="${PROJECT_VERSION}")
echoslice_target_defaults(echoslice)

# The HTTP endpoints of the live daemon (issue 8): Boost.Beast (header-only), JPEG through
# libjpeg-turbo, PNG through OpenImageIO.
find_package(JPEG REQUIRED)
target_sources(echoslice_daemon PRIVATE src/frame_encoder.cpp src/encoded_frames.cpp
  src/http_server.cpp)
target_link_libraries(echoslice_daemon PRIVATE JPEG::JPEG PkgConfig::OpenImageIO)
# The raw TCP frame stream for native clients (issue 8): Boost.Asio.
target_sources(echoslice_daemon PRIVATE src/frame_stream_protocol.cpp src/frame_stream_server.cpp
  src/bench_stream_command.cpp)

# The browser viewer (GET /): daemon/web/ embedded at build time, as the presets are.
set(web_files
  ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.html
  ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.js
  ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.css
)
include(EmbedTextFiles)
echoslice_embed_text_files(echoslice_daemon FUNCTION web_file FILES ${web_files})
target_sources(echoslice_daemon PRIVATE src/web_assets.cpp)

# The control API; its transfer-function presets are config/transfer/*.toml, embedded so that
# a remote command names a preset and never a file.
file(GLOB transfer_presets CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/transfer/*.toml)
echoslice_embed_text_files(echoslice_daemon FUNCTION transfer_preset_text FILES ${transfer_presets})
target_sources(echoslice_daemon PRIVATE src/controls.cpp)

# The live daemon (issue 7).
add_executable(echosliced src/echosliced_main.cpp)
target_link_libraries(echosliced PRIVATE echoslice::daemon CLI11::CLI11 fmt::fmt spdlog::spdlog)
target_compile_definitions(echosliced PRIVATE ECHOSLICE_VERSION="${PROJECT_VERSION}")
echoslice_target_defaults(echosliced)

# `cmake --install build`: the executables, the shipped configuration and the systemd unit.
include(GNUInstallDirs)
install(TARGETS echoslice echosliced RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/echoslice/config
        PATTERN "echosliced.service" EXCLUDE)
install(FILES ${PROJECT_SOURCE_DIR}/config/echosliced.service
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/systemd/system)
