# io/core: the scan model — a scan and its geometry, pixel formats, bounds, validation,
# timestamp order, the bounded scan queue, results, assertions, RGBA images, little-endian
# fields (Boost.Endian) — and reading the TOML files users write. Everything that
# reconstruction, render and filter need from io, without the readers, sources and their
# libraries (libusb, OpenIGTLink, pugixml). Its own include root, so that a module linking only
# the core cannot include the rest of io.
add_library(echoslice_io_core
  src/assert.cpp
  src/pixel_format.cpp
  src/scan.cpp
  src/scan_metadata.cpp
  src/scan_geometry.cpp
  src/scan_validator.cpp
  src/scan_bounds.cpp
  src/timestamp_order.cpp
  src/rgba_image.cpp
  src/image_metrics.cpp
  src/scan_queue.cpp
  src/toml_reading.cpp
)
add_library(echoslice::io_core ALIAS echoslice_io_core)
target_include_directories(echoslice_io_core PUBLIC include PRIVATE src)
target_link_libraries(echoslice_io_core
  PUBLIC glm::glm tomlplusplus::tomlplusplus Boost::headers
  PRIVATE fmt::fmt PkgConfig::OpenImageIO Threads::Threads)
echoslice_target_defaults(echoslice_io_core)
