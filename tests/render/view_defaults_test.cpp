// The defaults decided from the data: the window fitted to a histogram whose quantiles are
// known by construction, its hysteresis, a shape laid over a window (checked by evaluating
// both), the presets by name, and what a modality gets.

#include "echoslice/render/core/view_defaults.hpp"

#include <gtest/gtest.h>

namespace echoslice::render {
namespace {

// Counts per bin: `zeros` in bin 0, `noise` spread evenly over bins [a, b), `bright` in bin c.
reconstruction::IntensityHistogram histogram_of(std::uint32_t zeros, std::size_t a, std::size_t b,
                                                std::uint32_t per_bin, std::size_t c,
                                                std::uint32_t bright) {
  reconstruction::IntensitySummary summary;
  summary.histogram[0] = zeros;
  for (std::size_t bin = a; bin < b; ++bin) summary.histogram[bin] = per_bin;
  summary.histogram[c] += bright;
  reconstruction::IntensityHistogram histogram;
  histogram.add(summary);
  return histogram;
}

TEST(FitWindow, FromTheMedianAboveZeroToThe999thPercentile) {
  // 10 000 zeros (no data) are ignored; 1000 pixels in each of bins 10..29 (the noise floor,
  // median at bin 20); 0.1 % + a little in bin 200 (the seabed) sets the top.
  const auto histogram = histogram_of(10000, 10, 30, 1000, 200, 30);
  const IntensityWindow window = fit_window(histogram);
  EXPECT_NEAR(window.lo, 20.0 / 256.0, 0.5 / 256.0);
  EXPECT_GT(window.hi, 200.0 / 256.0);
  EXPECT_LE(window.hi, 201.0 / 256.0);
}

TEST(FitWindow, NothingAboveZeroGivesTheWholeRangeAndANarrowFitIsWidened) {
  EXPECT_EQ(fit_window(histogram_of(100, 0, 0, 0, 0, 0)), IntensityWindow{});
  const IntensityWindow narrow = fit_window(histogram_of(0, 100, 101, 1000, 100, 0));
  EXPECT_NEAR(narrow.hi - narrow.lo, kMinWindowWidth, 1e-12);
  const IntensityWindow top = fit_window(histogram_of(0, 255, 256, 1000, 255, 0));
  EXPECT_DOUBLE_EQ(top.hi, 1.0);
  EXPECT_NEAR(top.lo, 1.0 - kMinWindowWidth, 1e-12);
}

TEST(SettledWindow, KeepsTheWindowUntilAnEndMovesBeyondTheHysteresis) {
  const IntensityWindow current{0.2, 0.7};  // width 0.5: tolerance 0.05
  EXPECT_EQ(settled_window(current, {0.24, 0.66}), current);
  EXPECT_EQ(settled_window(current, {0.2, 0.76}), (IntensityWindow{0.2, 0.76}));
  EXPECT_EQ(settled_window(current, {0.1, 0.7}), (IntensityWindow{0.1, 0.7}));
}

TEST(Windowed, LaysTheShapeOverTheWindow) {
  const TransferFunction shape = default_transfer_function();
  const IntensityWindow window{0.2, 0.6};
  const TransferFunction laid = windowed(shape, window);
  for (double t = 0.0; t <= 1.0; t += 0.05) {
    const glm::dvec4 expected = shape.evaluate(t);
    const glm::dvec4 got = laid.evaluate(0.2 + 0.4 * t);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], expected[c], 1e-12) << "t " << t;
  }
  EXPECT_EQ(laid.evaluate(0.1), shape.evaluate(0.0));
  EXPECT_EQ(laid.evaluate(0.9), shape.evaluate(1.0));
  EXPECT_EQ(laid.reference_spacing_m(), shape.reference_spacing_m());
  // [0, 1] is the identity.
  EXPECT_EQ(windowed(shape, {}).points().size(), shape.points().size());
}

TEST(TransferPreset, NamesTheShippedFilesAndRefusesOthersListingThem) {
  for (const char* name : kTransferPresets) EXPECT_TRUE(transfer_preset(name).ok()) << name;
  const auto ultrasound = transfer_preset("ultrasound");
  EXPECT_EQ(ultrasound.value().reference_spacing_m(),
            ultrasound_transfer_function().reference_spacing_m());
  const auto unknown = transfer_preset("fish");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("\"fish\""), std::string::npos);
  EXPECT_NE(unknown.error().message.find("default, schools, ultrasound"), std::string::npos);
}

io::Scan scan_of(io::Modality modality, double time_s, std::uint8_t value) {
  io::Scan scan;
  scan.timestamp_s = time_s;
  scan.width = 8;
  scan.height = 8;
  scan.pixels.assign(64, value);
  scan.pixels[0] = 0;
  scan.metadata.modality = modality;
  return scan;
}

TEST(ApplyDataDefaults, TheModalityPicksThePresetAndOutlines) {
  reconstruction::ScanStore store(4);
  store.insert(scan_of(io::Modality::Ultrasound, 1.0, 100));
  RenderSettings settings;
  settings.outlines.enabled = true;
  std::optional<IntensityWindow> window;
  apply_data_defaults({}, 0.0, store, window, settings);
  EXPECT_EQ(settings.transfer.reference_spacing_m(),
            ultrasound_transfer_function().reference_spacing_m());
  EXPECT_FALSE(settings.outlines.enabled);
  ASSERT_TRUE(window.has_value());
  EXPECT_EQ(settings.window, *window);
  // What the user chose stays.
  RenderSettings chosen;
  chosen.outlines.enabled = true;
  chosen.transfer = transfer_preset("schools").value();
  ViewChoices choices;
  choices.transfer = true;
  choices.outlines = true;
  choices.window = IntensityWindow{0.1, 0.9};
  std::optional<IntensityWindow> unused;
  apply_data_defaults(choices, 0.0, store, unused, chosen);
  EXPECT_EQ(chosen.transfer.points().size(), transfer_preset("schools").value().points().size());
  EXPECT_TRUE(chosen.outlines.enabled);
  EXPECT_EQ(chosen.window, (IntensityWindow{0.1, 0.9}));
  // A file is absolute: no window unless one is given.
  ViewChoices file;
  file.transfer = true;
  file.transfer_is_file = true;
  RenderSettings from_file;
  apply_data_defaults(file, 0.0, store, unused, from_file);
  EXPECT_EQ(from_file.window, IntensityWindow{});
}

TEST(ApplyDataDefaults, SonarKeepsItsOutlinesAndTheThresholdApplies) {
  reconstruction::ScanStore store(4);
  store.insert(scan_of(io::Modality::Sonar, 1.0, 100));
  RenderSettings settings;
  settings.outlines.enabled = true;
  std::optional<IntensityWindow> window;
  apply_data_defaults({}, 0.5, store, window, settings);
  EXPECT_TRUE(settings.outlines.enabled);
  // The threshold is in the window's coordinates: transparent below its middle.
  const TransferFunction laid = windowed(settings.transfer, settings.window);
  const double lo = settings.window.lo, width = settings.window.hi - settings.window.lo;
  EXPECT_EQ(laid.evaluate(lo + 0.45 * width).a, 0.0);
  EXPECT_GT(laid.evaluate(lo + 0.95 * width).a, 0.0);
}

}  // namespace
}  // namespace echoslice::render
