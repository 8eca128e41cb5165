#pragma once
// A blocking client of the daemon's MJPEG stream (docs/protocol.md, "HTTP", "MJPEG"):
// GET /stream.mjpg, then one part at a time — "--BOUNDARY", its header lines, a blank line,
// Content-Length bytes of JPEG and a CRLF. Every call returns within its deadline; a part
// that breaks the format closes the connection, a deadline passed before a part began does
// not.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "echoslice/client/client_result.hpp"

namespace echoslice::client {

struct MjpegOptions {
  std::chrono::milliseconds deadline{10000};  // per call: connect + response head, a part
  std::string target = "/stream.mjpg";        // "/stream.mjpg?token=T" where a token is needed
  std::string token;                          // sent as Authorization: Bearer TOKEN when set
  std::size_t max_part_bytes = std::size_t{64} << 20;
  std::size_t max_head_bytes = 8192;  // a part's header lines
};

struct MjpegPart {
  std::string content_type;
  std::uint64_t content_length = 0;
  std::optional<std::uint64_t> number;       // X-Frame-Number
  std::optional<double> oldest_scan_time_s;  // X-Scan-Time-Range (6 decimals)
  std::optional<double> newest_scan_time_s;
  std::optional<std::uint64_t> settings_version;  // X-Settings-Version, where sent
  std::vector<std::uint8_t> jpeg;
  std::size_t wire_bytes = 0;  // the part as it came: header lines, JPEG, CRLF
};

// The header lines of one part (from "--BOUNDARY" up to, not including, the blank line) into
// `part`'s fields; Errc::malformed names the line at fault. Socket-free.
Status parse_mjpeg_part_head(std::string_view head, std::string_view boundary, MjpegPart& part);

class MjpegReader {
 public:
  // Connects, sends the GET and reads the response head: 200 with a multipart Content-Type
  // naming its boundary, or Errc::bad_response with the status and what the server said.
  static Result<MjpegReader> connect(const std::string& host, std::uint16_t port,
                                     const MjpegOptions& options = {});
  MjpegReader(MjpegReader&&) noexcept;
  MjpegReader& operator=(MjpegReader&&) noexcept;
  ~MjpegReader();

  const std::string& boundary() const;
  // The next part into `part` (its JPEG's capacity reused). The end of the stream, a
  // close-delimiter or the connection closed between parts, is boost::asio::error::eof.
  Status next_part(MjpegPart& part);
  Result<MjpegPart> next_part();

  bool is_open() const;
  void close();
  std::uint64_t bytes_read() const;  // from the socket, the response head included
  const std::string& peer() const;

 private:
  struct Impl;
  explicit MjpegReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::client
