#pragma once
// Small pieces the benchmark programs share.

#include <cctype>
#include <cstdint>
#include <string>

namespace echoslice::cli {

// The port of "ADDRESS:PORT" (a source's description, a server's address).
inline std::uint16_t port_after_colon(const std::string& text) {
  const auto colon = text.rfind(':');
  std::string digits;
  for (std::size_t i = colon + 1;
       i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); ++i)
    digits += text[i];
  return static_cast<std::uint16_t>(std::stoi(digits));
}

}  // namespace echoslice::cli
