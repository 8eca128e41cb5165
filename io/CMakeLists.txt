# io: the scan model, validation, recorded surveys on disk, real recordings (PLUS sequences,
# Kongsberg KMALL), synthetic surveys. No GL.
add_library(echoslice_io
  src/assert.cpp
  src/pixel_format.cpp
  src/scan.cpp
  src/scan_geometry.cpp
  src/scan_validator.cpp
  src/scan_bounds.cpp
  src/timestamp_order.cpp
  src/toml_support.cpp
  src/bitmap_file.cpp
  src/survey_manifest.cpp
  src/scan_files.cpp
  src/survey_reader.cpp
  src/survey_writer.cpp
  src/survey_summary.cpp
  src/rgba_image.cpp
  src/synthetic_survey.cpp
  src/synthetic_sonar.cpp
  src/synthetic_ultrasound.cpp
  src/wire_protocol.cpp
  src/scan_queue.cpp
  src/accept_failures.cpp
  src/tcp_scan_server.cpp
  src/tcp_scan_client.cpp
  src/stream_ingest.cpp
  src/synthetic_source.cpp
  src/igtl_client.cpp
  src/udp_fragments.cpp
  src/udp_reassembly.cpp
  src/udp_scan_receiver.cpp
  src/udp_scan_sender.cpp
  src/usb_scan_source.cpp
  src/recording_support.cpp
  src/sonar_amplitude.cpp
  src/plus_calibration.cpp
  src/plus_sequence.cpp
  src/kmall_reader.cpp
  src/recording.cpp
  src/scan_file_rejection.cpp
  src/replay_clock.cpp
  src/replay_source.cpp
  src/watched_directory_source.cpp
)
add_library(echoslice::io ALIAS echoslice_io)
target_include_directories(echoslice_io PUBLIC include PRIVATE src)
target_link_libraries(echoslice_io
  PUBLIC glm::glm
  PRIVATE fmt::fmt tomlplusplus::tomlplusplus PkgConfig::OpenImageIO ZLIB::ZLIB pugixml::pugixml
          Boost::headers Threads::Threads OpenIGTLink::OpenIGTLink)
# The USB scan source reads bulk endpoints through libusb.
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
target_link_libraries(echoslice_io PRIVATE PkgConfig::LIBUSB)
echoslice_target_defaults(echoslice_io)
