// The render thread: the only one that touches GL. It takes every queued scan at once into
// the store, applies control commands between frames, and renders a frame when scans arrived
// or the settings changed, at most daemon.max_frame_rate_hz (live_daemon.hpp), each at the
// quality the frame-time budget allows; a still scene's frames then refine to the configured
// image (render/core/frame_quality.hpp).

#include <algorithm>
#include <exception>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/pipeline/school_json.hpp"
#include "echoslice/reconstruction/store_admission.hpp"
#include "echoslice/render/core/frame_quality.hpp"
#include "echoslice/render/core/measures.hpp"
#include "echoslice/render/core/view_defaults.hpp"
#include "echoslice/render/headless_context.hpp"
#include "pipeline/live_daemon_impl.hpp"

namespace echoslice::daemon {

// A control command's new settings, taken between frames. A capacity the context cannot
// hold is refused here (the GL limit is known only on this thread) and the old one kept.
void LiveDaemon::Impl::take_controls(ControlledSettings& current,
                                     render::VolumeRenderer& renderer) {
  std::optional<ControlledSettings> newer = controls.newer_than(current.version);
  if (!newer) return;
  if (newer->capacity != current.capacity) {
    try {
      renderer.set_capacity(newer->capacity);
      queue.set_superseding_keep(newer->capacity);
      spdlog::info("control: store capacity {} → {} scans", current.capacity, newer->capacity);
    } catch (const std::exception& error) {
      spdlog::error("control: store.capacity {} refused: {}", newer->capacity, error.what());
      newer->capacity = current.capacity;
    }
  }
  current = std::move(*newer);
}

// Follow mode (render/core/camera_follow.hpp) unless a camera was set: the newest seconds
// of track framed, reached smoothly. Scans arrive while the newest entered the store within
// that many seconds.
namespace {

// What /status says of a frame rendered with `settings` from `store`.
ViewStatus view_status(const render::RenderSettings& settings,
                       const reconstruction::ScanStore& store, bool following) {
  const io::ScanMetadata metadata = render::live_metadata(store);
  const render::ColourScale scale = render::colour_scale(
      render::windowed(settings.transfer, settings.window), settings.window, metadata.db);
  ViewStatus view;
  view.modality = io::to_string(metadata.modality);
  view.window = {scale.lo, scale.hi};
  view.units = render::colour_scale_units(scale.db);
  view.lo_label = render::colour_scale_label(scale, scale.lo);
  view.hi_label = render::colour_scale_label(scale, scale.hi);
  double most_opaque = 0.0;
  for (const glm::dvec4& c : scale.strip) most_opaque = std::max(most_opaque, c.a);
  for (const glm::dvec4& c : scale.strip) {
    view.strip.push_back({c.r, c.g, c.b, most_opaque > 0.0 ? c.a / most_opaque : 0.0});
  }
  view.visible_from = scale.visible_from;
  view.on_frame = settings.colour_scale;
  view.following = following;
  view.near_field_m = store.near_field().depth_in_force_m();
  view.outline_threshold = settings.outlines.threshold;
  return view;
}

}  // namespace

bool LiveDaemon::Impl::follow_newest_scans(const render::ViewChoices& choices,
                                           const render::VolumeRenderer& renderer,
                                           render::CameraFollower& follower,
                                           render::RenderSettings& settings) {
  const reconstruction::ScanStore& store = renderer.store();
  bool arriving = false;
  {
    std::lock_guard lock(stats_mutex);
    arriving = last_stored_at && seconds_between(*last_stored_at, Clock::now()) < choices.follow_s;
  }
  if (settings.camera || store.empty() ||
      !render::follows(choices.follow, render::live_metadata(store).modality, arriving)) {
    follower.reset();
    return false;
  }
  const double aspect = static_cast<double>(settings.width) / settings.height;
  const render::FollowFraming framing = render::follow_framing(
      store, render::windowed(settings.transfer, settings.window), choices.follow_s, aspect);
  settings.camera = follower.next(framing.camera, framing.content, aspect);
  return true;
}

void LiveDaemon::Impl::detect_schools(const io::Scan& scan, const reconstruction::StoredScan& kept,
                                      const render::ViewChoices& choices) {
  // Sonar only (a probe's sweep has no schools); with render.bottom off, over the whole
  // water column.
  const io::Modality modality = scan.metadata.modality;
  if (modality != io::Modality::Sonar && kept.seabed_rows.empty()) return;
  school_detector.set_threshold(
      choices.outline_threshold.value_or(render::auto_outline_threshold(scan.metadata)));
  school_db = scan.metadata.db;
  const reconstruction::SchoolEvents events =
      school_detector.add(scan, kept.valid, kept.seabed_rows);
  school_counts.opened += events.opened.size();
  school_counts.closed += events.closed.size();
  school_counts.dropped += events.dropped.size();
  school_counts.merged += events.merged.size();
  if (events.opened.empty() && events.grown.empty() && events.closed.empty() &&
      events.merged.empty() && events.dropped.empty()) {
    return;
  }
  const std::vector<reconstruction::School> all = school_detector.schools();
  const auto school_of = [&](std::uint64_t id) -> nlohmann::json {
    for (const reconstruction::School& s : all) {
      if (s.id == id) return school_json(s, school_db);
    }
    return {{"id", id}};
  };
  const auto add = [&](const char* event, const std::vector<std::uint64_t>& ids) {
    for (const std::uint64_t id : ids) {
      if (pending_school_events.size() >= kMaxPendingSchoolEvents) return;
      pending_school_events.push_back({{"event", event}, {"school", school_of(id)}});
    }
  };
  add("opened", events.opened);
  add("grown", events.grown);
  add("merged", events.merged);
  add("closed", events.closed);
  add("dropped", events.dropped);
  for (const std::uint64_t id : events.closed) {
    for (const reconstruction::School& s : all) {
      if (s.id != id) continue;
      spdlog::info("school {}: {:.0f} m³ at {:.1f} m depth, pings {}–{}", s.id, s.volume_m3,
                   s.depth_m(), s.first_ping, s.last_ping);
    }
  }
}

SchoolsStatus LiveDaemon::Impl::school_status() const {
  SchoolsStatus s = school_counts;
  s.threshold = school_detector.rule().threshold;
  s.db = school_db;
  std::vector<reconstruction::School> all = school_detector.schools();
  s.open = static_cast<std::uint32_t>(std::count_if(
      all.begin(), all.end(), [](const reconstruction::School& x) { return x.open; }));
  // The open ones, then the newest closed, up to kListedSchools; by id.
  std::stable_partition(all.begin(), all.end(),
                        [](const reconstruction::School& x) { return x.open; });
  const std::size_t closed_from = s.open;
  if (all.size() > kListedSchools) {
    const std::size_t keep_closed = kListedSchools > closed_from ? kListedSchools - closed_from : 0;
    const std::size_t closed = all.size() - closed_from;
    all.erase(all.begin() + static_cast<std::ptrdiff_t>(closed_from),
              all.begin() + static_cast<std::ptrdiff_t>(closed_from + closed -
                                                        std::min(closed, keep_closed)));
    if (all.size() > kListedSchools) all.resize(kListedSchools);
  }
  std::sort(
      all.begin(), all.end(),
      [](const reconstruction::School& a, const reconstruction::School& b) { return a.id < b.id; });
  s.listed = std::move(all);
  return s;
}

std::vector<render::SchoolLabel> LiveDaemon::Impl::labels_in_view(
    const reconstruction::ScanStore& store) const {
  std::vector<render::SchoolLabel> labels;
  const std::vector<std::uint32_t> live = store.live_layers();
  if (live.empty()) return labels;
  // Schools seen by a live scan, newest first, as many as the status lists.
  const double oldest = store.layer(live.front()).timestamp_s;
  std::vector<reconstruction::School> all = school_detector.schools();
  for (auto it = all.rbegin(); it != all.rend() && labels.size() < kListedSchools; ++it) {
    if (it->last_time_s >= oldest && it->volume_m3 > 0.0)
      labels.push_back(render::school_label(*it));
  }
  return labels;
}

std::string LiveDaemon::Impl::open_schools_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (const reconstruction::School& s : school_detector.schools()) {
    if (s.open) out.push_back(school_json(s, school_db));
  }
  return out.dump();
}

void LiveDaemon::Impl::render_loop(std::promise<void>& ready) {
  std::unique_ptr<render::HeadlessContext> context;
  std::unique_ptr<render::VolumeRenderer> renderer;
  const std::uint32_t capacity = config.render.capacity.value_or(256);
  try {
    context = render::HeadlessContext::create();
    renderer = std::make_unique<render::VolumeRenderer>(
        capacity, config.render.time_to_live_s, config.render.tile_grid, config.render.near_field,
        config.render.seabed);
    std::lock_guard lock(stats_mutex);
    renderer_name = context->renderer();
  } catch (...) {
    ready.set_exception(std::current_exception());
    return;
  }
  // The store's rule judges each scan as it is queued, so the queue knows which scans the
  // store will keep and lets go of those it would evict unseen while a frame renders (on
  // llvmpipe a frame holds this thread for all of its time): a slow frame costs frames,
  // never ingest speed, and the queue holds at most a store's worth.
  queue.supersede_beyond(capacity, [this, admission = reconstruction::StoreAdmission(
                                              render::VolumeRenderer::largest_scan_side())](
                                       const io::Scan& scan) mutable {
    const io::Status admitted = admission.admit(scan);
    if (!admitted) {
      const std::uint64_t n = refused_on_arrival.fetch_add(1) + 1;
      if (worth_a_log_line(n)) {
        spdlog::warn("store refused a scan ({} refused on arrival so far): {}", n,
                     admitted.error().message);
      }
    }
    return static_cast<bool>(admitted);
  });
  ready.set_value();
  const auto frame_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / config.max_frame_rate_hz));
  Clock::time_point next_frame = Clock::now();
  std::uint64_t scans_since_frame = 0;
  std::uint64_t refusals_logged = 0;
  ControlledSettings current{config.render.settings, capacity, 0, config.render.choices, 0.0};
  std::optional<render::IntensityWindow> window_in_force;  // the fitted window's hysteresis
  render::CameraFollower follower;                         // camera.follow, frame to frame
  // Rendered, its pixels on their way back (VolumeRenderer::render_async): published as soon
  // as the GPU is done, while the thread waits for scans in short steps meanwhile.
  std::shared_ptr<Frame> in_flight;
  Clock::time_point in_flight_since;
  // Each frame's quality, from the times of the frames before it; the newest frame's level
  // (a degraded one is refined while nothing changes).
  render::QualityController quality(config.frame_budget_in_force_ms());
  std::optional<std::uint32_t> last_level;
  std::uint32_t in_flight_configured_planes = 0;
  Clock::time_point last_change = Clock::now();  // a scan stored or the settings changed
  const auto still_after =
      std::max(std::chrono::duration_cast<Clock::duration>(kStillAfter),
               3 * std::chrono::duration_cast<Clock::duration>(
                       std::chrono::duration<double>(1.0 / config.max_frame_rate_hz)));
  const auto publish_in_flight = [&] {
    in_flight->image = std::move(*renderer->collect_frame());
    in_flight->rendered_at = Clock::now();
    in_flight->render_ms = 1e3 * seconds_between(in_flight_since, in_flight->rendered_at);
    quality.observe(in_flight->quality.level, in_flight_configured_planes, in_flight->render_ms);
    last_level = in_flight->quality.level;
    {
      std::lock_guard lock(stats_mutex);
      in_flight->number = ++frame_count;
      last_render_ms = in_flight->render_ms;
      last_quality = in_flight->quality;
      if (frames_at_level.size() <= last_quality.level)
        frames_at_level.resize(last_quality.level + 1);
      ++frames_at_level[last_quality.level];
      full_quality_ms = quality.predicted_ms(0, in_flight_configured_planes).value_or(0.0);
    }
    frames.publish(std::move(in_flight));
  };
  // What is queued into the store, counted (the superseded too); returns how many.
  const auto take_queued = [&](std::chrono::milliseconds wait) -> std::uint64_t {
    const std::vector<io::Scan> batch = queue.take_all(wait);
    const std::uint64_t let_go = queue.take_superseded();
    if (let_go > 0) {
      std::lock_guard lock(stats_mutex);
      stored += let_go;
      superseded += let_go;
    }
    if (batch.empty()) return let_go;
    const std::vector<io::Status> inserted = renderer->insert_batch(
        batch, [&](const io::Scan& scan, const reconstruction::StoredScan& s) {
          detect_schools(scan, s, current.choices);
        });
    std::uint64_t ok = 0;
    for (const io::Status& status : inserted) {
      if (status) {
        ++ok;
      } else if (worth_a_log_line(++refusals_logged)) {
        spdlog::warn("store refused a scan ({} refused so far): {}", refusals_logged,
                     status.error().message);
      }
    }
    std::lock_guard lock(stats_mutex);
    stored += ok;
    refused += inserted.size() - ok;
    schools = school_status();
    live_scans = static_cast<std::uint32_t>(renderer->store().live_layers().size());
    if (ok > 0) {
      newest_scan_time_s = renderer->store().newest().timestamp_s;  // a refused one is not
      last_stored_at = Clock::now();
    }
    return let_go + ok;
  };
  try {
    while (!stopping.load()) {
      if (in_flight && renderer->frame_ready()) publish_in_flight();
      take_controls(current, *renderer);
      // A frame is due when scans arrived or a command changed the settings since the last.
      // (A follow camera still on its way counts: the view settles where the framing is.)
      const bool settings_changed =
          current.version != rendered_settings_version || !follower.settled();
      // A scene still for kStillAfter whose newest frame was degraded by the budget is
      // rendered once more, exactly (a live stream's gap between two pings is no stillness).
      const bool refine_due =
          !in_flight && last_level && *last_level > 0 && Clock::now() - last_change >= still_after;
      // Wait for scans, but not past the next frame when one is already due.
      const auto wait = in_flight ? std::chrono::milliseconds(1)
                        : scans_since_frame > 0 || settings_changed || refine_due
                            ? std::chrono::duration_cast<std::chrono::milliseconds>(
                                  std::max(Clock::duration::zero(), next_frame - Clock::now()))
                            : std::chrono::milliseconds(100);
      scans_since_frame += take_queued(std::max(wait, std::chrono::milliseconds(1)));
      const bool changed = scans_since_frame > 0 || settings_changed;
      if (changed) last_change = Clock::now();
      if (in_flight || (!changed && !refine_due) || Clock::now() < next_frame) {
        continue;
      }
      if (config.render_delay_s > 0.0) {  // fault injection: a slow GPU
        std::this_thread::sleep_for(std::chrono::duration<double>(config.render_delay_s));
      }
      const auto begin = Clock::now();
      auto frame = std::make_shared<Frame>();
      render::RenderSettings settings = current.settings;
      render::apply_data_defaults(current.choices, current.threshold, renderer->store(),
                                  window_in_force, settings);
      if (settings.outlines.enabled)
        settings.measures.school_labels = labels_in_view(renderer->store());
      const bool following = follow_newest_scans(current.choices, *renderer, follower, settings);
      const std::uint32_t level =
          quality.next_level(!changed, renderer->last_frame().configured_planes);
      const render::RenderSettings rendered = render::at_quality_level(settings, level);
      renderer->render_async(rendered);
      in_flight_configured_planes = renderer->last_frame().configured_planes;
      frame->quality = render::frame_quality(rendered, level);
      frame->quality.planes = renderer->last_frame().planes;
      frame->quality.planes_per_step = renderer->last_frame().planes_per_step;
      frame->quality.budget_ms = quality.budget_ms();
      frame->quality.refining = !changed;
      frame->settings = settings;
      // Not value_or: that would work out the default framing (ms for a full store) for a
      // frame whose camera is set or follows.
      frame->camera = settings.camera ? *settings.camera : renderer->default_camera(settings);
      frame->settings.camera = frame->camera;
      frame->settings_version = current.version;
      frame->schools_json = open_schools_json();
      frame->school_events_json = pending_school_events.dump();
      pending_school_events = nlohmann::json::array();
      const reconstruction::ScanStore& store = renderer->store();
      const std::vector<std::uint32_t> live = store.live_layers();
      frame->scans = static_cast<std::uint32_t>(live.size());
      if (!live.empty()) {
        frame->oldest_scan_time_s = store.layer(live.front()).timestamp_s;
        frame->newest_scan_time_s = store.layer(live.back()).timestamp_s;
      }
      ViewStatus frame_view = view_status(settings, store, following);
      {
        std::lock_guard lock(stats_mutex);
        if (scans_since_frame > 0) scans_without_own_frame += scans_since_frame - 1;
        rendered_settings_version = current.version;
        view = std::move(frame_view);
      }
      in_flight = std::move(frame);
      in_flight_since = begin;
      scans_since_frame = 0;
      next_frame = std::max(next_frame + frame_period, begin);
    }
    if (in_flight) publish_in_flight();  // a clean stop publishes the last frame rendered
    // And keeps every scan a source accepted: what is queued until stop() has stopped the
    // sources and closes the queue enters the store (the status counts it), though no frame
    // shows it. Once the queue is closed and empty nothing more can arrive.
    std::uint64_t drained = 0;
    for (;;) {
      const bool closed = queue.closed();
      const std::uint64_t taken = take_queued(std::chrono::milliseconds(10));
      if (taken == 0 && closed && queue.size() == 0) break;
      drained += taken;
    }
    if (drained > 0) spdlog::info("stop: {} queued scans entered the store", drained);
  } catch (const std::exception& error) {
    spdlog::error("render thread stopped: {}", error.what());
    render_failed.store(true);
    queue.close();  // nothing takes scans now: producers must not wait for room
  }
}

}  // namespace echoslice::daemon
