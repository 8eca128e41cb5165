// The near-field cut on scans whose pixels are written here (every expected row count is
// worked out from those pixels), and on the two real ultrasound sweeps, whose bands were
// measured apart from this code: a Python script over the .mha's raw bytes found each
// spine scan's band to end 141–176 rows down (half of its 445 image columns at ≥ 128), and
// no band in any N-wire scan (water under the probe).

#include "echoslice/reconstruction/near_field.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "echoslice/io/recordings/plus_sequence.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "fixtures/shared_data.hpp"

namespace echoslice::reconstruction {
namespace {

constexpr std::uint32_t kWidth = 100;
constexpr std::uint32_t kHeight = 80;
// Columns 20–79 hold the image; 0–19 and 80–99 are the black margins beside a linear probe.
constexpr std::uint32_t kFirstColumn = 20;
constexpr std::uint32_t kColumns = 60;

// Rows [band_start, band_end): `bright_columns` of the image's columns at 200/255, the rest
// at 60/255; below them speckle at 60/255; the margins 0.
io::Scan ultrasound_scan(std::uint32_t band_start, std::uint32_t band_end,
                         std::uint32_t bright_columns = 42) {
  io::Scan scan;
  scan.width = kWidth;
  scan.height = kHeight;
  scan.geometry = io::CartesianGeometry{{1e-4, 2e-4}, {0.0, 0.0}};
  scan.metadata = {io::Modality::Ultrasound, std::nullopt};
  scan.pixels.assign(std::size_t{kWidth} * kHeight, 0);
  for (std::uint32_t v = 0; v < kHeight; ++v) {
    for (std::uint32_t i = 0; i < kColumns; ++i) {
      const bool bright = v >= band_start && v < band_end && i < bright_columns;
      scan.pixels[v * kWidth + kFirstColumn + i] = bright ? 200 : 60;
    }
  }
  return scan;
}

io::PixelRect whole() { return {0, 0, kWidth, kHeight}; }

TEST(NearField, TheSaturatedBandEndsAtTheFirstRowWithLessThanHalfTheImageBright) {
  // 42 of the 60 image columns (70 %) bright in rows 0–24; the margins do not count, or 42
  // of 100 columns would be under half.
  EXPECT_EQ(saturated_band_rows(ultrasound_scan(0, 25), whole()), 25u);
  // 30 of 60 is half: still saturated; 29 is not.
  EXPECT_EQ(saturated_band_rows(ultrasound_scan(0, 25, 30), whole()), 25u);
  EXPECT_EQ(saturated_band_rows(ultrasound_scan(0, 25, 29), whole()), 0u);
}

TEST(NearField, RowsWithoutSignalAboveTheBandAreCutWithIt) {
  io::Scan scan = ultrasound_scan(3, 25);
  std::fill(scan.pixels.begin(), scan.pixels.begin() + 3 * kWidth, 0);  // rows 0–2: no signal
  EXPECT_EQ(saturated_band_rows(scan, whole()), 25u);
}

TEST(NearField, ABrightBandDeeperDownOrOverHalfTheImageIsNotANearField) {
  // Starting at row 10: more than 5 % of 80 rows (4) below the first row with signal.
  EXPECT_EQ(saturated_band_rows(ultrasound_scan(10, 30), whole()), 0u);
  // Starting at row 4: within the 5 %.
  EXPECT_EQ(saturated_band_rows(ultrasound_scan(4, 30), whole()), 30u);
  // Rows 0–39 reach half of the 80 rows: the scan is bright, not over-gained near the probe.
  EXPECT_EQ(saturated_band_rows(ultrasound_scan(0, 40), whole()), 0u);
  EXPECT_EQ(saturated_band_rows(ultrasound_scan(0, 39), whole()), 39u);
}

TEST(NearField, TheBandIsMeasuredWithinTheValidExtent) {
  const io::Scan scan = ultrasound_scan(0, 25);
  // The clip rectangle starts at row 10: 15 of its rows are in the band.
  EXPECT_EQ(saturated_band_rows(scan, {kFirstColumn, 10, kColumns, 70}), 15u);
}

TEST(NearField, SixteenBitAndFloatPixelsGiveTheSameBand) {
  const io::Scan u8 = ultrasound_scan(0, 25);
  io::Scan u16 = u8, f32 = u8;
  u16.pixel_format = io::PixelFormat::U16;
  f32.pixel_format = io::PixelFormat::F32;
  u16.pixels.assign(u8.pixels.size() * 2, 0);
  f32.pixels.assign(u8.pixels.size() * 4, 0);
  for (std::size_t i = 0; i < u8.pixels.size(); ++i) {
    const std::uint16_t wide = static_cast<std::uint16_t>(u8.pixels[i] * 257);
    const float real = u8.pixels[i] / 255.0f;
    std::memcpy(u16.pixels.data() + 2 * i, &wide, 2);
    std::memcpy(f32.pixels.data() + 4 * i, &real, 4);
  }
  EXPECT_EQ(saturated_band_rows(u16, whole()), 25u);
  EXPECT_EQ(saturated_band_rows(f32, whole()), 25u);
}

TEST(NearField, AutoCutsUltrasoundOnlyAndKeepsOneBandWithinTheHysteresis) {
  NearFieldCut cut({NearField::Mode::Saturated});
  io::Scan sonar = ultrasound_scan(0, 25);
  sonar.metadata.modality = io::Modality::Sonar;
  EXPECT_EQ(cut.apply(sonar, whole()), whole());
  EXPECT_EQ(cut.rows_in_force(), 0u);

  EXPECT_EQ(cut.apply(ultrasound_scan(0, 25), whole()), (io::PixelRect{0, 25, kWidth, 55}));
  EXPECT_DOUBLE_EQ(cut.depth_in_force_m(), 25 * 2e-4);
  // Within 10 % of 80 rows (8) of 25: the deeper of the two.
  EXPECT_EQ(cut.apply(ultrasound_scan(0, 19), whole()).y, 25u);
  EXPECT_EQ(cut.apply(ultrasound_scan(0, 30), whole()).y, 30u);
  // The probe lifted (no band): farther off, replaced; and put back.
  EXPECT_EQ(cut.apply(ultrasound_scan(0, 0), whole()).y, 0u);
  EXPECT_EQ(cut.apply(ultrasound_scan(0, 22), whole()).y, 22u);
}

TEST(NearField, ADepthCutsItsRowsFromEveryScanCartesianOrFan) {
  NearFieldCut cut({NearField::Mode::Depth, 0.003});
  // 3 mm at 0.2 mm a row: 15 rows.
  EXPECT_EQ(cut.apply(ultrasound_scan(0, 0), whole()), (io::PixelRect{0, 15, kWidth, 65}));
  // A clip rectangle from row 10 loses the 5 rows of it within 3 mm; one from row 20 none.
  EXPECT_EQ(cut.apply(ultrasound_scan(0, 0), {0, 10, kWidth, 70}).y, 15u);
  EXPECT_EQ(cut.apply(ultrasound_scan(0, 0), {0, 20, kWidth, 60}).y, 20u);
  io::Scan fan = ultrasound_scan(0, 0);
  fan.metadata.modality = io::Modality::Sonar;
  fan.geometry = io::FanGeometry{-60.0, 60.0, {}, 0.0, 8.0};  // 0.1 m a row
  NearFieldCut deep({NearField::Mode::Depth, 1.0});
  EXPECT_EQ(deep.apply(fan, whole()).y, 10u);
  // Never the whole scan: a row stays.
  NearFieldCut all({NearField::Mode::Depth, 100.0});
  EXPECT_EQ(all.apply(fan, whole()).height, 1u);
  EXPECT_EQ(NearFieldCut({NearField::Mode::Off}).apply(fan, whole()), whole());
}

TEST(NearField, TheStoreKeepsTheBandOutOfTheValidExtentAndTheHistogram) {
  ScanStore store(4, std::nullopt, 1, {NearField::Mode::Saturated});
  io::Scan scan = ultrasound_scan(0, 25);
  store.insert(scan);
  EXPECT_EQ(store.newest().valid, (io::PixelRect{0, 25, kWidth, 55}));
  // No 200s left in the histogram: 55 rows × 60 columns of 60/255, the margins' zeros.
  const auto& histogram = store.newest().intensities.histogram;
  EXPECT_EQ(histogram[static_cast<std::size_t>(200.0 / 255.0 * 256.0)], 0u);
  EXPECT_EQ(histogram[static_cast<std::size_t>(60.0 / 255.0 * 256.0)], 55u * kColumns);
  EXPECT_FLOAT_EQ(store.newest().max_intensity, 60.0f / 255.0f);
  // Off (the store's own default) keeps every row.
  ScanStore whole_scans(4);
  whole_scans.insert(scan);
  EXPECT_EQ(whole_scans.newest().valid, whole());
}

std::vector<std::uint32_t> bands_of(const char* sweep, const char* device_set) {
  using testing::shared_data_dir;
  auto calibration = io::read_plus_calibration(shared_data_dir() / device_set);
  EXPECT_TRUE(calibration.ok()) << calibration.error().message;
  auto reader = io::PlusSequenceReader::open(shared_data_dir() / sweep, calibration.value());
  EXPECT_TRUE(reader.ok()) << reader.error().message;
  std::vector<std::uint32_t> bands;
  reader->read(
      [&](io::Scan&& scan) { bands.push_back(saturated_band_rows(scan, scan.valid_rect())); });
  return bands;
}

TEST(NearField, TheSpineSweepsBandIsFoundInEveryScanAndTheNwireSweepHasNone) {
  constexpr const char* kSpine = "ultrasound/SpinePhantomFreehand.igs.mha";
  constexpr const char* kSpineXml =
      "ultrasound/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml";
  constexpr const char* kNwire = "ultrasound/NwirePhantomFreehand.igs.mha";
  constexpr const char* kNwireXml =
      "ultrasound/PlusDeviceSet_NwirePhantomFreehand_vtkVolumeReconstructorTest2.xml";
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  ECHOSLICE_REQUIRE_SHARED_DATA(kNwire);
  const std::vector<std::uint32_t> spine = bands_of(kSpine, kSpineXml);
  ASSERT_EQ(spine.size(), 21u);
  for (std::size_t i = 0; i < spine.size(); ++i) {
    // ±3 rows of the script's 141–176: its columns were found on every other row.
    EXPECT_GE(spine[i], 138u) << "scan " << i;
    EXPECT_LE(spine[i], 179u) << "scan " << i;
  }
  const std::vector<std::uint32_t> nwire = bands_of(kNwire, kNwireXml);
  ASSERT_EQ(nwire.size(), 97u);
  EXPECT_EQ(std::count(nwire.begin(), nwire.end(), 0u), 97) << "a band in the N-wire sweep";
}

}  // namespace
}  // namespace echoslice::reconstruction
