# client: echoslice::client, the one client library of the daemon's protocols
# (docs/protocol.md) — the raw frame stream and MJPEG readers (blocking, a deadline per call,
# errors as values) and the WebSocket's messages. What a third party links to talk to
# echosliced, and what the benchmarks and the viewer use: GL-free, and nothing of the daemon
# (a rule in cmake/EchosliceDependencyRules.cmake). Its own include root.
add_library(echoslice_client
  src/client_result.cpp
  src/deadline_connection.cpp
  src/frame_stream_messages.cpp
  src/frame_stream_reader.cpp
  src/mjpeg_reader.cpp
  src/websocket_messages.cpp
)
add_library(echoslice::client ALIAS echoslice_client)
target_include_directories(echoslice_client PUBLIC include PRIVATE src)
target_link_libraries(echoslice_client
  PUBLIC echoslice::io_core Boost::headers
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
echoslice_target_defaults(echoslice_client)
