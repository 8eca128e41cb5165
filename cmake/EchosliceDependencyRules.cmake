# The dependency rules of docs/architecture.md, checked when CMake configures: a target that
# reaches a library it must not (directly or through what it links) stops the configuration
# with the path that leads there. Static libraries carry their private dependencies as
# $<LINK_ONLY:…> in INTERFACE_LINK_LIBRARIES; those count, since they end up on the link line.

# Every target `target` links, transitively, into the variable `out`.
function(echoslice_link_closure target out)
  set(seen "")
  set(pending ${target})
  while(pending)
    list(POP_FRONT pending current)
    if(current IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${current})
    if(NOT TARGET ${current})
      continue()
    endif()
    get_target_property(aliased ${current} ALIASED_TARGET)
    if(aliased)
      list(APPEND pending ${aliased})
      continue()
    endif()
    set(links "")
    get_target_property(type ${current} TYPE)
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(direct ${current} LINK_LIBRARIES)
      if(direct)
        list(APPEND links ${direct})
      endif()
    endif()
    get_target_property(interface ${current} INTERFACE_LINK_LIBRARIES)
    if(interface)
      list(APPEND links ${interface})
    endif()
    foreach(link IN LISTS links)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" link "${link}")
      if(NOT link MATCHES "^\\$<" AND NOT link IN_LIST seen)
        list(APPEND pending ${link})
      endif()
    endforeach()
  endwhile()
  list(REMOVE_ITEM seen ${target})
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

# echoslice_forbid_links(TARGETS t… FORBIDDEN lib… REASON text)
function(echoslice_forbid_links)
  cmake_parse_arguments(RULE "" "REASON" "TARGETS;FORBIDDEN" ${ARGN})
  foreach(target IN LISTS RULE_TARGETS)
    echoslice_link_closure(${target} closure)
    foreach(forbidden IN LISTS RULE_FORBIDDEN)
      if(forbidden IN_LIST closure)
        message(FATAL_ERROR "${target} links ${forbidden}: ${RULE_REASON}. Everything ${target} links: ${closure}")
      endif()
    endforeach()
  endforeach()
endfunction()

function(echoslice_check_dependency_rules)
  # The scan model and what is built on it reach none of the readers' and sources' libraries.
  echoslice_forbid_links(
    TARGETS echoslice_io_core echoslice_reconstruction echoslice_filter echoslice_render_core
            echoslice_render echoslice_render_window
    FORBIDDEN echoslice_io PkgConfig::LIBUSB OpenIGTLink::OpenIGTLink pugixml::pugixml
              pugixml::shared pugixml::static pugixml
    REASON "reconstruction, render and filter build on io/core (the scan model) alone")
  # GL only in render and render/window; the GL-free cores start where there is no GL driver.
  echoslice_forbid_links(
    TARGETS echoslice_io_core echoslice_io echoslice_reconstruction echoslice_filter
            echoslice_render_core echoslice_daemon_core echoslice_viewer
    FORBIDDEN echoslice_render echoslice_render_window PkgConfig::epoxy glfw PkgConfig::imgui
    REASON "only echoslice_render and echoslice_render_window include GL; the configuration, \
controls, servers and the viewer's logic are GL-free")
  # The service renders headless: no window, no display, no ImGui.
  echoslice_forbid_links(
    TARGETS echoslice_render echoslice_daemon echosliced echoslice
    FORBIDDEN echoslice_render_window glfw PkgConfig::imgui
    REASON "echosliced and echoslice render headless (EGL) and link no window library")
  # Layers point one way: io ← reconstruction ← render ← daemon ← cli, viewer.
  echoslice_forbid_links(TARGETS echoslice_io echoslice_io_core
    FORBIDDEN echoslice_reconstruction echoslice_render_core echoslice_daemon_core
              echoslice_daemon echoslice_viewer
    REASON "io depends on nothing of echoslice's")
  echoslice_forbid_links(
    TARGETS echoslice_reconstruction echoslice_render_core echoslice_render
            echoslice_render_window echoslice_filter
    FORBIDDEN echoslice_daemon_core echoslice_daemon echoslice_viewer echoslice_viewer_local
    REASON "the daemon and the viewer are built on render, not the other way round")
  echoslice_forbid_links(TARGETS echoslice_daemon_core echoslice_daemon echosliced
    FORBIDDEN echoslice_viewer echoslice_viewer_local
    REASON "the service does not link the viewer")
  # The client library is what a third party links to talk to echosliced: the protocols over
  # sockets, on the scan model's little-endian fields; no GL, nothing of the daemon.
  echoslice_forbid_links(TARGETS echoslice_client
    FORBIDDEN echoslice_daemon_core echoslice_daemon echoslice_render echoslice_render_window
              echoslice_render_core echoslice_viewer echoslice_viewer_local echoslice_io
              PkgConfig::epoxy glfw PkgConfig::imgui
    REASON "echoslice::client speaks docs/protocol.md from the other end: it links io/core, \
Boost, fmt and nlohmann-json, no GL and no daemon library")
  message(STATUS "echoslice: dependency rules hold (cmake/EchosliceDependencyRules.cmake)")
endfunction()
