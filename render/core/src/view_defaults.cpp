#include "echoslice/render/core/view_defaults.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/render/core/framing.hpp"

namespace echoslice::render {

namespace detail {
std::string_view transfer_preset_text(std::string_view file_name);  // embedded at build time
}  // namespace detail

io::Result<TransferFunction> transfer_preset(std::string_view name) {
  // Parsed once: the daemon asks for the modality's preset every frame.
  static const std::vector<io::Result<TransferFunction>> parsed = [] {
    std::vector<io::Result<TransferFunction>> all;
    for (const char* preset : kTransferPresets) {
      const std::string file = std::string(preset) + ".toml";
      all.push_back(
          TransferFunction::parse(detail::transfer_preset_text(file), "transfer/" + file));
    }
    return all;
  }();
  for (std::size_t i = 0; i < kTransferPresets.size(); ++i) {
    if (name == kTransferPresets[i]) return parsed[i];
  }
  std::string names;
  for (const char* preset : kTransferPresets) {
    names += (names.empty() ? "" : ", ") + std::string(preset);
  }
  return io::Error{fmt::format("\"{}\" is not a transfer-function preset ({})", name, names)};
}

IntensityWindow fit_window(const reconstruction::IntensityHistogram& histogram) {
  // Quantiles of the pixels above the lowest bin, from the whole histogram's.
  const std::uint64_t lowest = histogram.counts()[0];
  const std::uint64_t total = histogram.total();
  if (total <= lowest) return {};
  const double zero_fraction = static_cast<double>(lowest) / static_cast<double>(total);
  const auto above_lowest = [&](double q) {
    return histogram.quantile(zero_fraction + q * (1.0 - zero_fraction));
  };
  IntensityWindow window{above_lowest(0.5), above_lowest(0.999)};
  window.hi = std::min(1.0, std::max(window.hi, window.lo + kMinWindowWidth));
  window.lo = std::max(0.0, std::min(window.lo, window.hi - kMinWindowWidth));
  return window;
}

reconstruction::IntensityHistogram live_histogram(const reconstruction::ScanStore& store) {
  reconstruction::IntensityHistogram histogram;
  for (const std::uint32_t layer : store.live_layers()) {
    histogram.add(store.layer(layer).intensities);
  }
  return histogram;
}

IntensityWindow settled_window(const IntensityWindow& current, const IntensityWindow& fitted) {
  const double tolerance = kWindowHysteresis * (current.hi - current.lo);
  if (std::abs(fitted.lo - current.lo) > tolerance ||
      std::abs(fitted.hi - current.hi) > tolerance) {
    return fitted;
  }
  return current;
}

ModalityDefaults modality_defaults(io::Modality modality) {
  if (modality == io::Modality::Ultrasound) return {"ultrasound", false};
  return {"default", true};
}

io::ScanMetadata live_metadata(const reconstruction::ScanStore& store) {
  if (store.empty()) return {};
  return store.newest().metadata;
}

double sheet_thickness(const reconstruction::ScanStore& store) {
  const std::vector<std::uint32_t> live = store.live_layers();
  if (live.size() < 2 || live.size() >= kSheetScans) return 0.0;
  const glm::dmat4& first = store.layer(live.front()).pose;
  const glm::dmat4& last = store.layer(live.back()).pose;
  const glm::dvec3 normal = glm::normalize(glm::dvec3(last[2]));
  return std::abs(glm::dot(glm::dvec3(last[3]) - glm::dvec3(first[3]), normal));
}

double auto_outline_threshold(const io::ScanMetadata& metadata) {
  if (metadata.db && metadata.db->quantity == io::DbQuantity::Sv) {
    const io::DbScale& db = *metadata.db;
    return std::clamp((kSchoolThresholdSvDb - db.at_zero_db) / (db.at_one_db - db.at_zero_db), 0.0,
                      1.0);
  }
  return kOutlineThresholdIntensity;
}

void apply_data_defaults(const ViewChoices& choices, double threshold,
                         const reconstruction::ScanStore& store,
                         std::optional<IntensityWindow>& window_in_force,
                         RenderSettings& settings) {
  const ModalityDefaults defaults = modality_defaults(live_metadata(store).modality);
  if (!choices.transfer) {
    auto preset = transfer_preset(defaults.transfer_preset);
    ECHOSLICE_ASSERT(preset.ok(), "the built-in presets parse");
    settings.transfer = preset.value().thresholded(threshold);
    // A few scans seen face-on are thinner than the preset's reference path: its opacities
    // then refer to the sheet's thickness, so that a sheet shows its echoes as a volume
    // that deep would (otherwise a few pings over 0.4 m of track stay faint).
    const double thickness = sheet_thickness(store);
    if (thickness > 0.0 && thickness < settings.transfer.reference_spacing_m()) {
      settings.transfer = TransferFunction(thickness, settings.transfer.points());
    }
  }
  if (choices.window) {
    settings.window = *choices.window;
  } else if (choices.transfer_is_file) {
    settings.window = {};
  } else if (!store.empty()) {
    const IntensityWindow fitted = fit_window(live_histogram(store));
    window_in_force = window_in_force ? settled_window(*window_in_force, fitted) : fitted;
    settings.window = *window_in_force;
  }
  if (!choices.outlines && !defaults.outlines) settings.outlines.enabled = false;
  settings.outlines.threshold = choices.outline_threshold
                                    ? *choices.outline_threshold
                                    : auto_outline_threshold(live_metadata(store));
  if (!choices.colour_scale) settings.colour_scale = true;
}

}  // namespace echoslice::render
