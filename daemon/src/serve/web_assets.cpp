#include "web_assets.hpp"

#include <array>
#include <string>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::daemon {

namespace detail {
std::string_view web_file(std::string_view name);  // embedded_web.cpp (generated)
}

namespace {

struct Route {
  std::string_view path;
  std::string_view file;
  const char* content_type;
};

// The page refers to its script and style by these paths (viewer.html); one route each,
// so a file added to daemon/web/ is not served until it is named here.
constexpr std::array kRoutes = {
    Route{"/", "viewer.html", "text/html; charset=utf-8"},
    Route{"/index.html", "viewer.html", "text/html; charset=utf-8"},
    Route{"/viewer.js", "viewer.js", "text/javascript; charset=utf-8"},
    Route{"/viewer.css", "viewer.css", "text/css; charset=utf-8"},
};

}  // namespace

std::optional<WebAsset> web_asset(std::string_view path) {
  for (const Route& route : kRoutes) {
    if (route.path != path) continue;
    const std::string_view body = detail::web_file(route.file);
    ECHOSLICE_ASSERT(!body.empty(),
                     "a web route names a file daemon/CMakeLists.txt does not embed");
    return WebAsset{body, route.content_type};
  }
  return std::nullopt;
}

std::string web_asset_paths() {
  std::string paths;
  for (const Route& route : kRoutes) paths += (paths.empty() ? "" : ", ") + std::string(route.path);
  return paths;
}

}  // namespace echoslice::daemon
