# echoslice::client against the daemon's servers in process (FrameStreamServer, HttpServer:
# the other end, written independently of the client) and against scripted servers on
# loopback sending what the daemon never would (network; no GL context).
add_executable(echoslice_client_tests frame_stream_reader_test.cpp mjpeg_reader_test.cpp
  websocket_messages_test.cpp)
target_include_directories(echoslice_client_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_client_tests PRIVATE echoslice::client echoslice::daemon_core
  Boost::headers Threads::Threads GTest::gmock GTest::gtest_main)
echoslice_target_defaults(echoslice_client_tests)
gtest_discover_tests(echoslice_client_tests DISCOVERY_TIMEOUT 60)
echoslice_test_labels(echoslice_client_tests network)
