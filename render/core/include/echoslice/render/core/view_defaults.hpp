#pragma once
// The one place that decides what a frame gets from the data when the user did not say
// (docs/rendering.md, "Defaults"): the transfer-function preset, shadow colours and outlines
// by modality (io::ScanMetadata), and the window on the intensity axis that a preset's
// shape is laid over, fitted to the live scans' histogram. `echoslice render`, echosliced
// (its frames and /status, which the browser reads) and the viewer all ask here.

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_metadata.hpp"
#include "echoslice/reconstruction/intensity_summary.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "echoslice/render/core/camera_follow.hpp"
#include "echoslice/render/core/render_settings.hpp"
#include "echoslice/render/core/transfer_function.hpp"

namespace echoslice::render {

// The presets by name: config/transfer/NAME.toml, embedded in the build.
inline constexpr std::array<const char*, 3> kTransferPresets = {"default", "schools", "ultrasound"};
io::Result<TransferFunction> transfer_preset(std::string_view name);

// Fitted to a histogram: from the noise floor — the median of the pixels above the lowest
// bin, since exact zeros are no data (outside an ultrasound sector, below a sonar's dB
// range) — to the 99.9th percentile of those pixels (as Echoview's display threshold and
// range: the background at the bottom, the strongest echoes at the top). At least
// kMinWindowWidth wide, within [0, 1]; [0, 1] when nothing is above the lowest bin.
IntensityWindow fit_window(const reconstruction::IntensityHistogram& histogram);
inline constexpr double kMinWindowWidth = 0.05;
// The histogram of the store's live scans.
reconstruction::IntensityHistogram live_histogram(const reconstruction::ScanStore& store);

// While scans arrive: the window in force stays until an end of the new fit has moved by more
// than kWindowHysteresis of its width, so colours do not flicker from frame to frame.
inline constexpr double kWindowHysteresis = 0.1;
IntensityWindow settled_window(const IntensityWindow& current, const IntensityWindow& fitted);

// What a modality gets unless the user chose.
struct ModalityDefaults {
  const char* transfer_preset = "default";
  bool outlines = true;  // temporal outlines suit a vessel's track, not a probe's sweep
};
ModalityDefaults modality_defaults(io::Modality modality);

// The newest live scan's metadata (Unknown when the store is empty).
io::ScanMetadata live_metadata(const reconstruction::ScanStore& store);

// A sheet's thickness (fewer than kSheetScans live scans): the distance from the first live
// scan's plane to the last's along the latter's normal; 0 for one scan or a volume.
double sheet_thickness(const reconstruction::ScanStore& store);

// The outline (and school) threshold the data decide: Sv data −50 dB (between plankton
// layers, about −60 dB, and fish schools, −55 to −30 dB: the usual school-detection
// threshold); other data 0.75 of the intensity scale.
inline constexpr double kSchoolThresholdSvDb = -50.0;
inline constexpr double kOutlineThresholdIntensity = 0.75;
double auto_outline_threshold(const io::ScanMetadata& metadata);

// What the user chose; everything else is decided from the data.
struct ViewChoices {
  bool transfer = false;          // a transfer function was given (a preset or a file)
  bool transfer_is_file = false;  // … a file: its own intensities, no window unless `window`
  std::optional<IntensityWindow> window;    // render.window = [lo, hi]; none: "auto", fitted
  bool outlines = false;                    // outline.enabled was given
  std::optional<double> outline_threshold;  // outline.threshold; none: "auto" (below)
  bool colour_scale = false;                // render.colour_scale was given (default: on)
  std::optional<bool> follow;               // camera.follow; none: "auto" (follows())
  double follow_s = kFollowSeconds;         // camera.follow_s: the newest seconds in view
};

// The settings a frame of the live store is rendered with: `settings` as configured, with
// what `choices` leaves open decided from the store — the modality's preset (thresholded at
// `threshold`, the control API's render.threshold), the window (fitted; `window_in_force`
// is the previous frame's, for the hysteresis, and is updated), outlines off where the
// modality has none, the colour scale on; a preset's opacities refer to a sheet's thickness
// where that is less than its reference path.
void apply_data_defaults(const ViewChoices& choices, double threshold,
                         const reconstruction::ScanStore& store,
                         std::optional<IntensityWindow>& window_in_force, RenderSettings& settings);

}  // namespace echoslice::render
