#pragma once
// The browser viewer's files (daemon/web/), embedded at build time: what GET / and the
// files the page loads answer with. Nothing is read from disk at run time, so the daemon
// serves the page on a ship's LAN with no install step and no network beyond itself.

#include <optional>
#include <string>
#include <string_view>

namespace echoslice::daemon {

struct WebAsset {
  std::string_view body;
  const char* content_type;  // with charset for text
};

// The asset served at `path` (the request target without its query): "/" and
// "/index.html" are viewer.html; none for a path that is not a viewer file.
std::optional<WebAsset> web_asset(std::string_view path);

// The paths web_asset() answers, comma-separated, for the 404 message's list.
std::string web_asset_paths();

}  // namespace echoslice::daemon
