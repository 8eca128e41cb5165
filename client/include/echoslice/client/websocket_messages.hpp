#pragma once
// The daemon's WebSocket (/ws) messages (docs/protocol.md, "WebSocket"), without the socket:
// the text messages the server sends (a frame's header, its binary JPEG next; a command's
// reply) parsed into typed values, and the target a client asks for. The connection itself
// is the program's (the viewer runs it asynchronously on its own thread).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

#include "echoslice/client/client_result.hpp"

namespace echoslice::client {

// What a client lets a message be: a frame is a JPEG of up to 8192² pixels.
inline constexpr std::size_t kMaxWebSocketMessageBytes = std::size_t{64} << 20;
// What the server takes: a longer command closes the connection.
inline constexpr std::size_t kMaxWebSocketCommandBytes = 16 * 1024;

// {"type": "frame", …}: the binary message after it is the frame's image.
struct WebSocketFrameHeader {
  std::uint64_t number = 0;  // 1, 2, … in rendering order
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::string format;       // "jpeg"
  std::uint64_t bytes = 0;  // the image message's length
  double oldest_scan_time_s = 0.0;
  double newest_scan_time_s = 0.0;
  std::uint64_t settings_version = 0;  // the commands applied when it was rendered
};

// {"type": "reply", …}: the answer to one command, in the order they were sent.
struct WebSocketReply {
  unsigned status = 200;  // the status POST /control would have answered
  bool ok = false;
  std::uint64_t version = 0;  // ok: the settings version it made
  std::string error;          // not ok: why ("control: light.tilt: …")
};

// A message of a type this client does not know: a later server's, to be ignored.
struct OtherWebSocketMessage {
  std::string type;
};

using WebSocketMessage = std::variant<WebSocketFrameHeader, WebSocketReply, OtherWebSocketMessage>;

// One text message from the server; Errc::malformed names the field at fault (text that is
// not a JSON object, a frame or reply field missing or of the wrong type).
Result<WebSocketMessage> parse_websocket_message(std::string_view text);

// "/ws", or "/ws?token=TOKEN" with http.control_token (the daemon takes it undecoded).
std::string websocket_target(std::string_view token);

}  // namespace echoslice::client
