// What the recordings say their scans are, on the shipped files: PLUS sequences are
// ultrasound without a dB scale; KMALL water column is sonar whose intensities are the
// amplitudes in dB between the --db-range ends; a survey written from either keeps it.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/recordings/kmall_reader.hpp"
#include "echoslice/io/recordings/plus_sequence.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::io {
namespace {

using ::testing::HasSubstr;
using testing::read_file;
using testing::shared_data_dir;
using testing::TempDir;

const std::string kSpine = "ultrasound/SpinePhantomFreehand.igs.mha";
const std::string kNwire = "ultrasound/NwirePhantomFreehand.igs.mha";
const std::string kEm2040 = "sonar/kmall/em2040-tampa-bay.kmall";
const std::string kEm2042 = "sonar/kmall/em2042-ostend.kmall";

const ScanMetadata kUltrasound{Modality::Ultrasound, std::nullopt};

std::vector<Scan> read_all(const Recording& recording, std::size_t at_most = 1000) {
  std::vector<Scan> scans;
  const SurveyReadReport report = recording.read([&](Scan&& scan) {
    if (scans.size() < at_most) scans.push_back(std::move(scan));
  });
  EXPECT_THAT(report.problems, ::testing::IsEmpty());
  return scans;
}

Recording open_or_die(const std::string& relative, const RecordingOptions& options = {}) {
  auto recording = open_recording(shared_data_dir() / relative, options);
  if (!recording.ok()) throw std::runtime_error(recording.error().message);
  return std::move(recording.value());
}

TEST(RecordingMetadata, PlusSequencesAreUltrasoundWithoutADbScale) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  ECHOSLICE_REQUIRE_SHARED_DATA(kNwire);
  for (const std::string& file : {kSpine, kNwire}) {
    SCOPED_TRACE(file);
    const Recording recording = open_or_die(file);
    EXPECT_EQ(recording.manifest().default_metadata, kUltrasound);
    const std::vector<Scan> scans = read_all(recording);
    ASSERT_EQ(scans.size(), file == kSpine ? 21u : 97u);
    for (const Scan& scan : scans) EXPECT_EQ(scan.metadata, kUltrasound) << scan.sequence;
  }
}

TEST(RecordingMetadata, KmallIsSonarAmplitudeInDbBetweenTheDbRangeEnds) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040);
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2042);
  const ScanMetadata defaults{Modality::Sonar, DbScale{DbQuantity::Amplitude, -40.0, 20.0}};
  const Recording em2040 = open_or_die(kEm2040);
  EXPECT_EQ(em2040.manifest().default_metadata, defaults);
  for (const Scan& scan : read_all(em2040)) EXPECT_EQ(scan.metadata, defaults) << scan.sequence;

  // The int8 amplitudes' whole span, −64 … 63.5 dB, in f32 intensities: the scale turns every
  // intensity back into a multiple of the format's 0.5 dB step (a wrong scale would not).
  RecordingOptions options;
  options.db_range = DbRange{-64.0, 63.5};
  options.sonar_pixel_format = PixelFormat::F32;
  const Recording em2042 = open_or_die(kEm2042, options);
  const ScanMetadata wide{Modality::Sonar, DbScale{DbQuantity::Amplitude, -64.0, 63.5}};
  EXPECT_EQ(em2042.manifest().default_metadata, wide);
  const std::vector<Scan> scans = read_all(em2042);
  ASSERT_FALSE(scans.empty());
  std::size_t off_step = 0, samples = 0;
  for (const Scan& scan : scans) {
    ASSERT_EQ(scan.metadata, wide);
    for (std::uint32_t v = 0; v < scan.height; ++v) {
      for (std::uint32_t u = 0; u < scan.width; ++u) {
        const double db = scan.metadata.db->db(scan.intensity(u, v));
        off_step += std::abs(2.0 * db - std::round(2.0 * db)) > 1e-3 ? 1 : 0;
        ++samples;
      }
    }
  }
  EXPECT_GT(samples, 100000u);
  EXPECT_EQ(off_step, 0u) << "of " << samples << " samples";
}

// As `echoslice convert` does: the recording's manifest and scans through SurveyWriter.
LoadedSurvey converted(const Recording& recording, const std::filesystem::path& to,
                       std::size_t at_most) {
  auto writer = SurveyWriter::create(to, recording.manifest());
  if (!writer.ok()) {
    ADD_FAILURE() << writer.error().message;
    return {};
  }
  for (const Scan& scan : read_all(recording, at_most)) EXPECT_TRUE(writer->write(scan).ok());
  auto loaded = load_survey(to);
  if (!loaded.ok()) {
    ADD_FAILURE() << loaded.error().message;
    return {};
  }
  return std::move(loaded.value());
}

TEST(RecordingMetadata, ASurveyWrittenFromARecordingKeepsItsMetadata) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040);
  TempDir dir;
  const LoadedSurvey plus = converted(open_or_die(kSpine), dir / "spine", 3);
  EXPECT_EQ(plus.manifest.default_metadata, kUltrasound);
  ASSERT_EQ(plus.scans.size(), 3u);
  for (const Scan& scan : plus.scans) EXPECT_EQ(scan.metadata, kUltrasound);
  EXPECT_THAT(read_file(dir / "spine/survey.toml"),
              HasSubstr("[metadata]\nmodality = \"ultrasound\"\n"));

  RecordingOptions options;
  options.db_range = DbRange{-55.5, 12.25};
  const LoadedSurvey kmall = converted(open_or_die(kEm2040, options), dir / "em2040", 6);
  const ScanMetadata sonar{Modality::Sonar, DbScale{DbQuantity::Amplitude, -55.5, 12.25}};
  EXPECT_EQ(kmall.manifest.default_metadata, sonar);
  ASSERT_EQ(kmall.scans.size(), 6u);
  for (const Scan& scan : kmall.scans) EXPECT_EQ(scan.metadata, sonar);
  EXPECT_THAT(read_file(dir / "em2040/survey.toml"),
              HasSubstr("db_quantity = \"amplitude\"\ndb_range = [-55.5, 12.25]"));
  // Every scan inherits it: no header repeats it.
  EXPECT_THAT(read_file(dir / "em2040/scans/000003.toml"), ::testing::Not(HasSubstr("metadata")));
}

}  // namespace
}  // namespace echoslice::io
