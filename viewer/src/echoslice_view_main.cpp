// echoslice-view: the live viewer. Local mode runs the daemon's pipeline in this process on
// any source (the synthetic survey by default); the window shows its frames, and the mouse,
// the keyboard and the panel send control commands (docs/protocol.md, "Control"). Rendering
// runs on the pipeline's own thread: the window never waits for a frame.

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <deque>
#include <exception>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <imgui.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/config/config_keys.hpp"
#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/control/controls.hpp"
#include "echoslice/daemon/pipeline/allocator_tuning.hpp"
#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/render/window/frame_presenter.hpp"
#include "echoslice/render/window/window_context.hpp"
#include "echoslice/render/window/window_ui.hpp"
#include "echoslice/viewer/interaction.hpp"
#include "echoslice/viewer/local_backend.hpp"
#include "echoslice/viewer/remote_backend.hpp"
#include "echoslice/viewer/viewer_script.hpp"

namespace {

using namespace echoslice;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

// The status line: the pipeline's rates and counts, and this window's own frame rate.
std::string status_line(const std::string& status_text, double shown_per_s) {
  const json s = json::parse(status_text, nullptr, false);
  if (!s.is_object() || !s.contains("store")) return "waiting for the first status…";
  double ingest = 0.0;
  for (const auto& source : s["sources"]) ingest += source.value("accepted_per_s", 0.0);
  const double age = s["store"].value("newest_scan_age_s", -1.0);
  const std::string age_text =
      age >= 0.0 ? fmt::format("newest scan {:.1f} s ago", age) : std::string("no scan yet");
  return fmt::format(
      "{:.1f} frames/s rendered, {:.1f} shown · {} scans stored, {} live · {} · "
      "ingest {:.1f} scans/s · {} scans without own frame",
      s["frames"].value("per_s", 0.0), shown_per_s, s["store"].value("stored", 0),
      s["store"].value("live_scans", 0), age_text, ingest,
      s["frames"].value("scans_without_own_frame", 0));
}

// The panel is at most this fraction of the window's width (and kPanelMaxWidth_px): from
// its corner at the left it never reaches the picture's centre.
constexpr float kPanelMaxFraction = 0.38f;
constexpr float kPanelMaxWidth_px = 420.0f;

// `text` cut to `width` pixels in the panel's font, its middle replaced by "..." (the
// built-in font has no "…"): a source's kind at the start and its file name at the end both
// stay readable.
std::string elided(const std::string& text, float width) {
  if (ImGui::CalcTextSize(text.c_str()).x <= width) return text;
  const std::string ellipsis = "...";
  std::size_t keep = text.size();
  std::string cut;
  do {
    keep = keep * 9 / 10;
    std::size_t head = keep / 2, tail = keep - head;
    // Whole UTF-8 characters only: not from inside a multi-byte sequence.
    while (head > 0 && (static_cast<unsigned char>(text[head]) & 0xC0) == 0x80) --head;
    std::size_t tail_from = text.size() - tail;
    while (tail_from < text.size() && (static_cast<unsigned char>(text[tail_from]) & 0xC0) == 0x80)
      ++tail_from;
    cut = text.substr(0, head) + ellipsis + text.substr(tail_from);
  } while (keep > 8 && ImGui::CalcTextSize(cut.c_str()).x > width);
  return cut;
}

// The panel: the same commands the shortcuts send, plus the status line and the shortcuts.
void draw_panel(viewer::Interaction& interaction, const std::string& status,
                const std::string& message, const std::string& description) {
  const float max_width =
      std::min(kPanelMaxWidth_px, kPanelMaxFraction * ImGui::GetIO().DisplaySize.x);
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSizeConstraints(ImVec2(0.0f, 0.0f), ImVec2(max_width, FLT_MAX));
  ImGui::SetNextWindowBgAlpha(0.8f);
  ImGui::Begin("echoslice", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  const float text_width = max_width - 2.0f * ImGui::GetStyle().WindowPadding.x;
  ImGui::PushTextWrapPos(ImGui::GetCursorPosX() + text_width);
  // Room for the longest label ("transfer function") right of each control.
  ImGui::PushItemWidth(-ImGui::CalcTextSize("transfer function").x -
                       ImGui::GetStyle().ItemInnerSpacing.x);
  ImGui::TextUnformatted(elided(description, text_width).c_str());
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", description.c_str());
  ImGui::TextWrapped("%s", status.c_str());
  if (!message.empty()) ImGui::TextColored(ImVec4(1.0f, 0.5f, 0.4f, 1.0f), "%s", message.c_str());
  const viewer::ViewState& state = interaction.state();
  float tilt = static_cast<float>(state.light_tilt_deg);
  float azimuth = static_cast<float>(state.light_azimuth_deg);
  float aperture = static_cast<float>(state.light_aperture_deg);
  bool light_changed = ImGui::SliderFloat("light tilt", &tilt, 0.0f, 85.0f, "%.0f°");
  light_changed |= ImGui::SliderFloat("light azimuth", &azimuth, -180.0f, 180.0f, "%.0f°");
  light_changed |= ImGui::SliderFloat("light aperture", &aperture, 1.0f, 44.0f, "%.0f°");
  if (light_changed) interaction.set_light(tilt, azimuth, aperture);
  float threshold = static_cast<float>(state.threshold);
  if (ImGui::SliderFloat("threshold", &threshold, 0.0f, 1.0f, "%.2f"))
    interaction.set_threshold(threshold);
  float outline_threshold = static_cast<float>(state.outline_threshold);
  if (ImGui::SliderFloat("outline threshold", &outline_threshold, 0.0f, 1.0f, "%.2f"))
    interaction.set_outline_threshold(outline_threshold);
  const std::vector<std::string> transfers(daemon::kTransferPresets.begin(),
                                           daemon::kTransferPresets.end());
  const std::vector<std::string> shadows(daemon::kShadowPresets.begin(),
                                         daemon::kShadowPresets.end());
  for (const auto& [label, names, current, shadow] :
       {std::tuple{"transfer function", transfers, state.transfer_preset, false},
        std::tuple{"shadow colours", shadows, state.shadow_preset, true}}) {
    if (ImGui::BeginCombo(label, current.c_str())) {
      for (const std::string& name : names) {
        if (ImGui::Selectable(name.c_str(), current == name)) {
          shadow ? interaction.set_shadow_preset(name) : interaction.set_transfer_preset(name);
        }
      }
      ImGui::EndCombo();
    }
  }
  for (const auto& [label, key, on] :
       {std::tuple{"shadows (h)", daemon::keys::light_enabled, state.shadows},
        std::tuple{"outlines (o)", daemon::keys::outline_enabled, state.outlines},
        std::tuple{"legend (l)", daemon::keys::measures_legend, state.legend},
        std::tuple{"grid (g)", daemon::keys::measures_grid, state.grid}}) {
    bool value = on;
    if (ImGui::Checkbox(label, &value)) interaction.set_toggle(key, value);
  }
  if (ImGui::Button("reset view (r)")) interaction.reset_camera();
  if (ImGui::CollapsingHeader("shortcuts"))
    ImGui::TextUnformatted(viewer::Interaction::shortcuts().c_str());
  ImGui::PopItemWidth();
  ImGui::PopTextWrapPos();
  ImGui::End();
}

std::string timestamped_name() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "%Y%m%d-%H%M%S", std::localtime(&now));
  return fmt::format("echoslice-{}.png", text);
}

}  // namespace

int main(int argc, char** argv) {
  daemon::keep_scan_buffers_mapped();
  CLI::App app{
      "echoslice-view — the live viewer: a window on the illuminated volume of a scan stream.\n"
      "It runs the daemon's pipeline in this process on the sources of the configuration "
      "(config/echoslice.toml; --source adds one) or, with none, on the built-in synthetic "
      "sonar survey: fish schools under a circling vessel, new pings arriving. With "
      "--connect it shows a running daemon's frames instead (its /ws) and sends it the "
      "commands."};
  app.set_version_flag("--version", std::string("echoslice-view ") + ECHOSLICE_VERSION);
  app.footer("Mouse and keys:\n" + viewer::Interaction::shortcuts());
  std::string config_file;
  std::vector<std::string> overrides;
  std::vector<std::string> sources;
  std::uint32_t width = 1280;
  std::uint32_t height = 720;
  std::string script_file;
  std::string screenshot_dir = ".";
  bool no_panel = false;
  std::string connect;
  std::string token;
  auto* config_option =
      app.add_option("--config", config_file, "TOML configuration file (config/echoslice.toml)")
          ->check(CLI::ExistingFile);
  auto* set_option =
      app.add_option("--set", overrides, "Override one key, section.key=value; repeatable");
  auto* source_option =
      app.add_option("--source", sources, "Add a source as a TOML inline table; repeatable");
  app.add_option("--connect", connect,
                 "Remote mode: a daemon's URL (http://HOST:PORT/, as it logs it) instead of the "
                 "pipeline in this process")
      ->excludes(config_option)
      ->excludes(set_option)
      ->excludes(source_option);
  app.add_option("--token", token, "The daemon's http.control_token, when it has one");
  app.add_option("--width", width, "Window width in pixels")->check(CLI::Range(64u, 8192u));
  app.add_option("--height", height, "Window height in pixels")->check(CLI::Range(64u, 8192u));
  app.add_option("--screenshots", screenshot_dir, "Folder for the screenshots the s key saves");
  app.add_option("--script", script_file,
                 "Scripted input, one step a line (a test hook; see "
                 "viewer/include/echoslice/viewer/viewer_script.hpp)")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-panel", no_panel, "Start with the panel hidden (u shows it)");
  CLI11_PARSE(app, argc, argv);

  daemon::DaemonConfig config = daemon::default_daemon_config();
  // A person at the window wants to see what is new: outlines on, unless the configuration
  // or --set says otherwise (the daemon's default stays off for unattended frames).
  // Still a default: ultrasound has none (render::modality_defaults).
  daemon::apply_daemon_override("outline.enabled=true", config);
  config.render.choices.outlines = false;
  std::vector<viewer::ScriptStep> script;
  std::optional<viewer::RemoteAddress> remote;
  try {
    if (!connect.empty()) remote = viewer::parse_remote_address(connect);
    if (!config_file.empty()) daemon::apply_daemon_config_file(config_file, config);
    for (const std::string& assignment : overrides)
      daemon::apply_daemon_override(assignment, config);
    for (const std::string& source : sources) daemon::add_daemon_source(source, config);
    if (!script_file.empty()) script = viewer::read_viewer_script(script_file);
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice-view: {}\n", error.what());
    return 2;
  }

  try {
    render::WindowOptions options;
    options.width = width;
    options.height = height;
    options.title = "echoslice";
    auto window = render::WindowContext::create(options);
    render::FramePresenter presenter;
    render::WindowUi ui(*window);
    std::unique_ptr<viewer::ViewerBackend> backend_owner;
    if (remote) {
      backend_owner = std::make_unique<viewer::RemoteBackend>(*remote, token);
    } else {
      backend_owner = std::make_unique<viewer::LocalBackend>(std::move(config));
    }
    viewer::ViewerBackend& backend = *backend_owner;
    viewer::Interaction interaction;
    bool adopted = false;
    bool view_adopted = false;  // the "auto" outline threshold in force
    const std::string description = backend.description();
    spdlog::info("echoslice-view: {}", description);

    bool panel = !no_panel;
    std::uint64_t shown = 0;
    std::uint64_t shown_settings = 0;
    std::deque<Clock::time_point> shown_at;  // the last second's frames, for the shown rate
    Clock::time_point last_shown_at{};
    std::string message;
    Clock::time_point message_until{};
    render::PresentedRect rect;
    std::size_t next_step = 0;
    std::uint64_t wait_from = 0;  // the frame shown when a wait step began
    bool step_started = false;
    Clock::time_point step_deadline{};
    std::vector<render::InputEvent> injected;
    int exit_status = 0;
    bool quit = false;

    while (!window->should_close() && !quit) {
      window->wait_events(1.0 / 60.0);
      std::vector<render::InputEvent> events = window->take_events();
      events.insert(events.end(), injected.begin(), injected.end());
      injected.clear();
      for (const render::InputEvent& event : events) {
        const bool mouse = event.kind != render::InputEvent::Kind::Character &&
                           event.kind != render::InputEvent::Kind::Escape;
        if (mouse && ui.wants_mouse() && !interaction.dragging()) continue;
        if (!mouse && ui.wants_keyboard()) continue;
        interaction.handle(event, rect);
      }

      bool screenshot_now = false;
      std::filesystem::path screenshot_path;
      // The script: one step at a time, waits checked every loop.
      if (next_step < script.size()) {
        const viewer::ScriptStep& step = script[next_step];
        if (!step_started) {
          step_started = true;
          wait_from = shown;
          step_deadline = Clock::now() + std::chrono::seconds(120);
        }
        bool done = true;
        switch (step.kind) {
          case viewer::ScriptStep::Kind::WaitFrames:
            done = shown >= wait_from + static_cast<std::uint64_t>(step.count);
            break;
          case viewer::ScriptStep::Kind::WaitScans: {
            const json s = json::parse(backend.status_json(), nullptr, false);
            done = s.is_object() && s.contains("store") &&
                   s["store"].value("stored", std::uint64_t{0}) >=
                       static_cast<std::uint64_t>(step.count);
            break;
          }
          case viewer::ScriptStep::Kind::WaitSettled: {
            // Every command in the frame shown, every stored scan in a rendered frame (a
            // frame can take longer than the quiet time below), and no newer frame for a
            // while: the pipeline has nothing left to render (a finite survey, or one
            // between pings).
            const json s = json::parse(backend.status_json(), nullptr, false);
            const bool scans_in_frames =
                !s.is_object() || !s.contains("frames") ||
                s["frames"].value("rendered", std::uint64_t{0}) +
                        s["frames"].value("scans_without_own_frame", std::uint64_t{0}) >=
                    s["store"].value("stored", std::uint64_t{0});
            // And the newest frame is the configured image, not one the frame-time budget
            // degraded (a still scene's exact frame follows 0.5 s after the last change).
            const bool exact = !s.is_object() || !s.contains("frames") ||
                               !s["frames"].contains("quality") ||
                               s["frames"]["quality"].value("exact", true);
            done = !interaction.dragging() && shown > 0 && scans_in_frames && exact &&
                   shown_settings >= backend.accepted_version() &&
                   Clock::now() - last_shown_at > std::chrono::milliseconds(1500);
            break;
          }
          case viewer::ScriptStep::Kind::Drag: {
            const auto at = [&](render::InputEvent::Kind kind, double x, double y, bool pressed) {
              render::InputEvent e;
              e.kind = kind;
              e.x = x;
              e.y = y;
              e.button = step.button;
              e.pressed = pressed;
              e.shift = step.shift;
              return e;
            };
            // Pressed, moved, released: one event per loop would be a real drag's pace, but
            // coalescing makes the result the same; the moves go in one loop.
            interaction.handle(at(render::InputEvent::Kind::Button, step.x0, step.y0, true), rect);
            for (int i = 1; i <= 8; ++i) {
              const double t = i / 8.0;
              interaction.handle(
                  at(render::InputEvent::Kind::Move, step.x0 + t * (step.x1 - step.x0),
                     step.y0 + t * (step.y1 - step.y0), false),
                  rect);
            }
            interaction.handle(at(render::InputEvent::Kind::Button, step.x1, step.y1, false), rect);
            break;
          }
          case viewer::ScriptStep::Kind::Scroll: {
            render::InputEvent e;
            e.kind = render::InputEvent::Kind::Scroll;
            e.scroll = step.notches;
            interaction.handle(e, rect);
            break;
          }
          case viewer::ScriptStep::Kind::Key: {
            render::InputEvent e;
            e.kind = render::InputEvent::Kind::Character;
            e.codepoint = step.character;
            interaction.handle(e, rect);
            break;
          }
          case viewer::ScriptStep::Kind::Screenshot:
            screenshot_now = true;
            screenshot_path = step.path;
            break;
          case viewer::ScriptStep::Kind::Quit:
            quit = true;
            break;
        }
        if (done) {
          ++next_step;
          step_started = false;
        } else if (Clock::now() > step_deadline) {
          fmt::print(stderr, "echoslice-view: {}:{}: the step did not finish within 120 s\n",
                     script_file, step.line);
          exit_status = 3;
          quit = true;
        }
      }

      viewer::Actions actions = interaction.flush();
      for (const std::string& command : actions.commands) backend.send(command);
      if (actions.quit) quit = true;
      if (actions.toggle_panel) panel = !panel;
      for (std::string& m : backend.take_messages()) {
        spdlog::warn("control refused: {}", m);
        message = std::move(m);
        message_until = Clock::now() + std::chrono::seconds(8);
      }
      if (Clock::now() > message_until) message.clear();

      // The panel starts from the settings in force (remote: once the first status came).
      if (!adopted || !view_adopted) {
        const json s = json::parse(backend.status_json(), nullptr, false);
        if (!adopted && s.is_object() && s.contains("controls")) {
          interaction.adopt(s["controls"].dump());
          adopted = true;
          // "auto": the outline threshold the data decide, once a frame has shown it.
          const json& controls = s["controls"];
          view_adopted = !(controls.contains(daemon::keys::outline_threshold) &&
                           controls[daemon::keys::outline_threshold].is_string());
        }
        if (adopted && !view_adopted && s.is_object() && s.contains("view")) {
          interaction.adopt_view(s["view"].dump());
          view_adopted = true;
        }
      }
      if (auto frame = backend.newer_frame(shown)) {
        presenter.upload(frame->image);
        shown = frame->number;
        shown_settings = frame->settings_version;
        shown_at.push_back(Clock::now());
        last_shown_at = Clock::now();
      }
      while (!shown_at.empty() && Clock::now() - shown_at.front() > std::chrono::seconds(1)) {
        shown_at.pop_front();
      }
      rect = presenter.draw(window->framebuffer_width(), window->framebuffer_height());
      ui.begin_frame();
      const std::string status =
          status_line(backend.status_json(), static_cast<double>(shown_at.size()));
      if (panel) draw_panel(interaction, status, message, description);
      ui.end_frame();
      if (actions.screenshot) {
        screenshot_now = true;
        screenshot_path = std::filesystem::path(screenshot_dir) / timestamped_name();
      }
      if (screenshot_now) {
        const io::Status written = io::write_image(screenshot_path, window->read_back());
        if (written) {
          spdlog::info("screenshot: {}", screenshot_path.string());
        } else {
          spdlog::error("screenshot: {}", written.error().message);
          message = written.error().message;
          message_until = Clock::now() + std::chrono::seconds(8);
        }
      }
      window->swap_buffers();
    }
    return exit_status;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice-view: {}\n", error.what());
    return 2;
  }
}
