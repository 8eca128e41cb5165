// The WebSocket's text messages read with nlohmann::json; the fields and their types are
// docs/protocol.md's ("WebSocket", "Control").

#include "echoslice/client/websocket_messages.hpp"

#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace echoslice::client {

namespace {

using nlohmann::json;

ClientError malformed(std::string_view message, std::string_view field, const char* accepted) {
  return {make_error_code(Errc::malformed),
          fmt::format("WebSocket {}: \"{}\" is missing or not {}", message, field, accepted)};
}

template <class T>
bool unsigned_field(const json& object, const char* name, T& into) {
  const auto at = object.find(name);
  if (at == object.end() || !at->is_number_unsigned()) return false;
  const auto value = at->get<std::uint64_t>();
  if (value > std::numeric_limits<T>::max()) return false;
  into = static_cast<T>(value);
  return true;
}

Result<WebSocketMessage> frame_header(const json& m) {
  WebSocketFrameHeader h;
  for (const auto& [name, into] : {std::pair<const char*, std::uint64_t*>{"number", &h.number},
                                   {"bytes", &h.bytes},
                                   {"settings_version", &h.settings_version}}) {
    if (!unsigned_field(m, name, *into))
      return malformed("frame header", name, "an unsigned integer");
  }
  if (!unsigned_field(m, "width", h.width)) {
    return malformed("frame header", "width", "a width in pixels");
  }
  if (!unsigned_field(m, "height", h.height)) {
    return malformed("frame header", "height", "a height in pixels");
  }
  const auto format = m.find("format");
  if (format == m.end() || !format->is_string()) {
    return malformed("frame header", "format", "a string (\"jpeg\")");
  }
  h.format = format->get<std::string>();
  const auto range = m.find("scan_time_range");
  if (range == m.end() || !range->is_array() || range->size() != 2 || !(*range)[0].is_number() ||
      !(*range)[1].is_number()) {
    return malformed("frame header", "scan_time_range", "two numbers [oldest, newest]");
  }
  h.oldest_scan_time_s = (*range)[0].get<double>();
  h.newest_scan_time_s = (*range)[1].get<double>();
  return WebSocketMessage{std::move(h)};
}

Result<WebSocketMessage> reply(const json& m) {
  WebSocketReply r;
  if (!unsigned_field(m, "status", r.status)) {
    return malformed("reply", "status", "an HTTP status");
  }
  const auto ok = m.find("ok");
  if (ok == m.end() || !ok->is_boolean()) return malformed("reply", "ok", "true or false");
  r.ok = ok->get<bool>();
  if (r.ok && !unsigned_field(m, "version", r.version)) {
    return malformed("reply", "version", "an unsigned integer (an accepted command's)");
  }
  if (!r.ok) {
    const auto error = m.find("error");
    if (error == m.end() || !error->is_string()) {
      return malformed("reply", "error", "a string (a refused command's)");
    }
    r.error = error->get<std::string>();
  }
  return WebSocketMessage{std::move(r)};
}

}  // namespace

Result<WebSocketMessage> parse_websocket_message(std::string_view text) {
  const json m = json::parse(text, nullptr, false);
  if (!m.is_object()) {
    return ClientError{
        make_error_code(Errc::malformed),
        fmt::format("WebSocket: a text message that is not a JSON object ({} bytes)", text.size())};
  }
  const auto type = m.find("type");
  if (type == m.end() || !type->is_string()) {
    return malformed("message", "type", "a string (\"frame\", \"reply\")");
  }
  const auto& name = type->get_ref<const std::string&>();
  if (name == "frame") return frame_header(m);
  if (name == "reply") return reply(m);
  return WebSocketMessage{OtherWebSocketMessage{name}};
}

std::string websocket_target(std::string_view token) {
  return token.empty() ? std::string("/ws") : "/ws?token=" + std::string(token);
}

}  // namespace echoslice::client
