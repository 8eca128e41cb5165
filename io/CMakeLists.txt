# io: the scan model (core/, a library of its own), and around it the survey directories on
# disk, real recordings (PLUS sequences, Kongsberg KMALL), synthetic surveys, the wire protocol,
# listening-socket helpers and the live sources. No GL.
add_subdirectory(core)

add_library(echoslice_io
  # survey/: a survey directory (manifest, scan TOML + bitmap pairs), read, written, summarised.
  src/survey/toml_support.cpp
  src/survey/metadata_table.cpp
  src/survey/bitmap_file.cpp
  src/survey/survey_manifest.cpp
  src/survey/scan_files.cpp
  src/survey/survey_reader.cpp
  src/survey/survey_writer.cpp
  src/survey/survey_summary.cpp
  # recordings/: real instrument recordings read as surveys.
  src/recordings/recording_support.cpp
  src/recordings/sonar_amplitude.cpp
  src/recordings/plus_calibration.cpp
  src/recordings/plus_header.cpp
  src/recordings/plus_frame_pose.cpp
  src/recordings/plus_sequence.cpp
  src/recordings/kmall_datagrams.cpp
  src/recordings/kmall_navigation.cpp
  src/recordings/kmall_reader.cpp
  src/recordings/recording.cpp
  # synthetic/: the built-in synthetic surveys (sonar, ultrasound).
  src/synthetic/synthetic_survey.cpp
  src/synthetic/synthetic_sonar.cpp
  src/synthetic/synthetic_ultrasound.cpp
  # wire/: the scan wire protocol (docs/protocol.md), UDP fragments and their reassembly.
  src/wire/wire_protocol.cpp
  src/wire/metadata_block.cpp
  src/wire/udp_fragments.cpp
  src/wire/udp_reassembly.cpp
  src/wire/udp_scan_sender.cpp
  # net/: what every listening socket shares (accept failures, retry).
  src/net/accept_failures.cpp
  # sources/: the live sources, each a thread feeding a ScanQueue.
  src/sources/stream_ingest.cpp
  src/sources/scan_file_rejection.cpp
  src/sources/tcp_scan_server.cpp
  src/sources/tcp_scan_client.cpp
  src/sources/synthetic_source.cpp
  src/sources/igtl_client.cpp
  src/sources/udp_scan_receiver.cpp
  src/sources/usb_scan_source.cpp
  src/sources/replay_clock.cpp
  src/sources/replay_source.cpp
  src/sources/watched_directory_source.cpp
)
add_library(echoslice::io ALIAS echoslice_io)
target_include_directories(echoslice_io PUBLIC include PRIVATE src)
target_link_libraries(echoslice_io
  PUBLIC echoslice::io_core glm::glm
  PRIVATE fmt::fmt tomlplusplus::tomlplusplus PkgConfig::OpenImageIO ZLIB::ZLIB pugixml::pugixml
          Boost::headers Threads::Threads OpenIGTLink::OpenIGTLink)
# The USB scan source reads bulk endpoints through libusb.
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
target_link_libraries(echoslice_io PRIVATE PkgConfig::LIBUSB)
echoslice_target_defaults(echoslice_io)
