// Every configuration key, once (an X-macro list; config_keys.hpp expands it). Each key's
// setter and getter are generated from its id (render_keys.cpp, daemon_keys.cpp define
// them); config/echoslice.toml documents each key (a test checks it), and no other code
// spells a key's name.
//
// ECHOSLICE_RENDER_KEY(id, "section.key", reload, control): a key of RenderOptions, read by
//   `echoslice render` and echosliced.
// ECHOSLICE_DAEMON_KEY(id, "section.key", reload): a key of echosliced's own sections.
//   reload   Live:    a SIGHUP reload applies it from the next frame
//            Restart: a reload keeps the running value and names the key (config_changes)
//            Once:    a reload neither applies nor names it (it bounds one run)
//   control  Set:     the control API sets it (controls.cpp), with the configuration's checks
//            Preset:  the control API names one of the built-in presets, never a file
//            No:      only the configuration sets it

#ifndef ECHOSLICE_RENDER_KEY
#define ECHOSLICE_RENDER_KEY(id, name, reload, control)
#endif
#ifndef ECHOSLICE_DAEMON_KEY
#define ECHOSLICE_DAEMON_KEY(id, name, reload)
#endif

ECHOSLICE_RENDER_KEY(render_width, "render.width", Live, Set)
ECHOSLICE_RENDER_KEY(render_height, "render.height", Live, Set)
ECHOSLICE_RENDER_KEY(render_planes, "render.planes", Live, Set)
ECHOSLICE_RENDER_KEY(render_sample_spacing, "render.sample_spacing", Live, Set)
ECHOSLICE_RENDER_KEY(render_skip, "render.skip", Live, Set)
ECHOSLICE_RENDER_KEY(render_skip_tolerance, "render.skip_tolerance", Live, Set)
ECHOSLICE_RENDER_KEY(render_compositing, "render.compositing", Live, Set)
ECHOSLICE_RENDER_KEY(render_background, "render.background", Live, Set)
ECHOSLICE_RENDER_KEY(render_transfer_function, "render.transfer_function", Live, Preset)
ECHOSLICE_RENDER_KEY(render_window, "render.window", Live, Set)
ECHOSLICE_RENDER_KEY(render_colour_scale, "render.colour_scale", Live, Set)
// A new tiling needs a new store.
ECHOSLICE_RENDER_KEY(render_tiles, "render.tiles", Restart, No)
// The near field is cut from scans as they are stored.
ECHOSLICE_RENDER_KEY(render_near_field, "render.near_field", Restart, No)
// So is each sonar scan's sea bottom found and its seabed marked.
ECHOSLICE_RENDER_KEY(render_bottom, "render.bottom", Restart, No)
ECHOSLICE_RENDER_KEY(render_bottom_back_step_m, "render.bottom_back_step_m", Restart, No)
ECHOSLICE_RENDER_KEY(render_seabed_style, "render.seabed_style", Live, Set)
ECHOSLICE_RENDER_KEY(camera_eye, "camera.eye", Live, Set)
ECHOSLICE_RENDER_KEY(camera_target, "camera.target", Live, Set)
ECHOSLICE_RENDER_KEY(camera_up, "camera.up", Live, Set)
ECHOSLICE_RENDER_KEY(camera_fov_deg, "camera.fov_deg", Live, Set)
ECHOSLICE_RENDER_KEY(camera_ortho_height_m, "camera.ortho_height_m", Live, Set)
ECHOSLICE_RENDER_KEY(camera_follow, "camera.follow", Live, Set)
ECHOSLICE_RENDER_KEY(camera_follow_s, "camera.follow_s", Live, Set)
ECHOSLICE_RENDER_KEY(light_enabled, "light.enabled", Live, Set)
ECHOSLICE_RENDER_KEY(light_tilt, "light.tilt", Live, Set)
ECHOSLICE_RENDER_KEY(light_azimuth, "light.azimuth", Live, Set)
ECHOSLICE_RENDER_KEY(light_aperture, "light.aperture", Live, Set)
ECHOSLICE_RENDER_KEY(light_falloff, "light.falloff", Live, Set)
ECHOSLICE_RENDER_KEY(shadow_transfer_function, "shadow.transfer_function", Live, Preset)
ECHOSLICE_RENDER_KEY(shadow_buffer_divisor, "shadow.buffer_divisor", Live, Set)
ECHOSLICE_RENDER_KEY(shadow_planes_per_step, "shadow.planes_per_step", Live, Set)
ECHOSLICE_RENDER_KEY(outline_enabled, "outline.enabled", Live, Set)
ECHOSLICE_RENDER_KEY(outline_threshold, "outline.threshold", Live, Set)
ECHOSLICE_RENDER_KEY(outline_bands, "outline.bands", Live, Set)
ECHOSLICE_RENDER_KEY(outline_band_duration_s, "outline.band_duration_s", Live, Set)
ECHOSLICE_RENDER_KEY(outline_scale_px, "outline.scale_px", Live, Set)
ECHOSLICE_RENDER_KEY(outline_colours, "outline.colours", Live, Set)
ECHOSLICE_RENDER_KEY(measures_legend, "measures.legend", Live, Set)
ECHOSLICE_RENDER_KEY(measures_depth_axis, "measures.depth_axis", Live, Set)
ECHOSLICE_RENDER_KEY(measures_grid, "measures.grid", Live, Set)
ECHOSLICE_RENDER_KEY(measures_grid_depth_m, "measures.grid_depth_m", Live, Set)
ECHOSLICE_RENDER_KEY(store_capacity, "store.capacity", Live, Set)
// The store's time-to-live and a scan's checks are fixed when the store and the sources start.
ECHOSLICE_RENDER_KEY(store_time_to_live_s, "store.time_to_live_s", Restart, No)
ECHOSLICE_RENDER_KEY(scan_max_width, "scan.max_width", Restart, No)
ECHOSLICE_RENDER_KEY(scan_max_height, "scan.max_height", Restart, No)
ECHOSLICE_RENDER_KEY(scan_orthonormal_tolerance, "scan.orthonormal_tolerance", Restart, No)

ECHOSLICE_DAEMON_KEY(daemon_max_frame_rate_hz, "daemon.max_frame_rate_hz", Restart)
ECHOSLICE_DAEMON_KEY(daemon_frame_budget_ms, "daemon.frame_budget_ms", Restart)
ECHOSLICE_DAEMON_KEY(daemon_status_interval_s, "daemon.status_interval_s", Restart)
ECHOSLICE_DAEMON_KEY(daemon_run_for_s, "daemon.run_for_s", Once)
ECHOSLICE_DAEMON_KEY(daemon_render_delay_s, "daemon.render_delay_s", Restart)
ECHOSLICE_DAEMON_KEY(ingest_queue_capacity, "ingest.queue_capacity", Restart)
ECHOSLICE_DAEMON_KEY(ingest_max_frame_bytes, "ingest.max_frame_bytes", Restart)
ECHOSLICE_DAEMON_KEY(ingest_default_source, "ingest.default_source", Restart)
ECHOSLICE_DAEMON_KEY(output_frame_file, "output.frame_file", Restart)
ECHOSLICE_DAEMON_KEY(output_frame_file_interval_s, "output.frame_file_interval_s", Restart)
ECHOSLICE_DAEMON_KEY(output_status_file, "output.status_file", Restart)
ECHOSLICE_DAEMON_KEY(output_frame_stream, "output.frame_stream", Restart)
ECHOSLICE_DAEMON_KEY(output_frame_stream_format, "output.frame_stream_format", Restart)
ECHOSLICE_DAEMON_KEY(output_frame_stream_max_clients, "output.frame_stream_max_clients", Restart)
ECHOSLICE_DAEMON_KEY(output_rtsp, "output.rtsp", Restart)
ECHOSLICE_DAEMON_KEY(output_hls, "output.hls", Restart)
ECHOSLICE_DAEMON_KEY(output_video_bitrate_kbps, "output.video_bitrate_kbps", Restart)
ECHOSLICE_DAEMON_KEY(output_video_keyframe_interval_s, "output.video_keyframe_interval_s", Restart)
ECHOSLICE_DAEMON_KEY(http_listen, "http.listen", Restart)
ECHOSLICE_DAEMON_KEY(http_max_clients, "http.max_clients", Restart)
ECHOSLICE_DAEMON_KEY(http_jpeg_quality, "http.jpeg_quality", Restart)
ECHOSLICE_DAEMON_KEY(http_control_token, "http.control_token", Restart)
ECHOSLICE_DAEMON_KEY(http_max_requests_per_s, "http.max_requests_per_s", Restart)

#undef ECHOSLICE_RENDER_KEY
#undef ECHOSLICE_DAEMON_KEY
