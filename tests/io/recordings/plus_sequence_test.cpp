// PLUS sequence metafiles: the shipped phantom sweeps (frame counts, timestamps, a pose
// computed by hand, skipped and truncated frames) and small hand-written .mha/.mhd/.nrrd files.

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include "echoslice/io/recordings/plus_calibration.hpp"
#include "echoslice/io/recordings/plus_sequence.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::io {
namespace {

using ::testing::HasSubstr;
using testing::read_file;
using testing::shared_data_dir;
using testing::TempDir;
using testing::write_file;

const std::string kSpine = "ultrasound/SpinePhantomFreehand.igs.mha";
const std::string kSpineXml = "ultrasound/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml";
const std::string kNwire = "ultrasound/NwirePhantomFreehand.igs.mha";
const std::string kNwireXml =
    "ultrasound/PlusDeviceSet_NwirePhantomFreehand_vtkVolumeReconstructorTest2.xml";

struct ReadAll {
  std::vector<Scan> scans;
  SurveyReadReport report;
};

ReadAll read_all(const PlusSequenceReader& reader) {
  ReadAll out;
  out.report = reader.read([&](Scan&& scan) { out.scans.push_back(std::move(scan)); });
  return out;
}

PlusSequenceReader open_or_die(const std::filesystem::path& file,
                               const std::optional<std::filesystem::path>& xml) {
  std::optional<PlusCalibration> calibration;
  if (xml) {
    auto c = read_plus_calibration(*xml);
    EXPECT_TRUE(c.ok()) << c.error().message;
    calibration = c.value();
  }
  auto reader = PlusSequenceReader::open(file, calibration);
  EXPECT_TRUE(reader.ok()) << reader.error().message;
  return std::move(reader.value());
}

TEST(PlusCalibration, ReadsImageToProbeAndTheClipRectangle) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kNwireXml);
  auto c = read_plus_calibration(shared_data_dir() / kNwireXml);
  ASSERT_TRUE(c.ok()) << c.error().message;
  // The XML: Matrix="-0.0094 -0.0739 -0.0028 -103.5322  0.0774 ...", ClipRectangleOrigin="167 62"
  // ClipRectangleSize="495 488", no fan attributes.
  EXPECT_DOUBLE_EQ(pose_element(c->image_to_probe_mm, 0), -0.0094);
  EXPECT_DOUBLE_EQ(pose_element(c->image_to_probe_mm, 3), -103.5322);
  EXPECT_DOUBLE_EQ(pose_element(c->image_to_probe_mm, 4), 0.0774);
  EXPECT_DOUBLE_EQ(pose_element(c->image_to_probe_mm, 11), -93.3);
  ASSERT_TRUE(c->clip_rect.has_value());
  EXPECT_EQ(*c->clip_rect, (PixelRect{167, 62, 495, 488}));
  EXPECT_FALSE(c->fan.has_value());
}

TEST(PlusSequence, SpinePhantomHas21FramesWithTheRecordedTimestamps) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  const auto reader = open_or_die(shared_data_dir() / kSpine, shared_data_dir() / kSpineXml);
  EXPECT_EQ(reader.frame_count(), 21u);
  EXPECT_EQ(reader.width(), 820u);
  EXPECT_EQ(reader.height(), 616u);
  EXPECT_EQ(reader.pixel_format(), PixelFormat::U8);
  const ReadAll all = read_all(reader);
  EXPECT_EQ(all.report.accepted, 21u);
  EXPECT_EQ(all.report.skipped, 0u);
  ASSERT_EQ(all.scans.size(), 21u);
  // Seq_Frame0000_Timestamp = 215.102186, Seq_Frame0001_Timestamp = 215.190114, last 216.947186.
  EXPECT_DOUBLE_EQ(all.scans[0].timestamp_s, 215.102186);
  EXPECT_DOUBLE_EQ(all.scans[1].timestamp_s, 215.190114);
  EXPECT_DOUBLE_EQ(all.scans[20].timestamp_s, 216.947186);
  // The XML's clip rectangle is the whole 820 × 616 image.
  EXPECT_EQ(all.scans[0].valid_rect(), (PixelRect{0, 0, 820, 616}));
  // The sweep is a spine phantom: real echoes, not an empty image.
  std::size_t bright = 0;
  for (std::uint8_t p : all.scans[10].pixels) bright += p > 128 ? 1 : 0;
  EXPECT_GT(bright, 1000u);
}

TEST(PlusSequence, SpineFrame0PoseMatchesTheChainComputedByHand) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  const auto reader = open_or_die(shared_data_dir() / kSpine, shared_data_dir() / kSpineXml);
  // By hand, from the header's frame 0 and the XML (millimetres, row-major):
  //   ReferenceToTracker = [0.949536 -0.208383 0.234431 264.096; -0.195717 -0.977686 -0.076326
  //     93.8733; 0.245105 0.0265923 -0.969132 3.0506]
  //   inverse(ReferenceToTracker) = [0.949536 -0.195716 0.245105 -233.143807; -0.208383
  //     -0.977685 0.026592 146.730645; 0.234431 -0.076326 -0.969132 -51.790889]
  //   ProbeToTracker = [0.231245 0.951424 -0.203269 172.641; -0.127436 -0.17751 -0.975833
  //     -98.0022; -0.964513 0.25156 0.0801977 -22.0262]
  //   ProbeToReference = inverse(R2T)·P2T = [0.00811 0.999811 0.017632 -55.433059; 0.050756
  //     -0.018022 0.998548 205.984725; 0.998678 -0.007203 -0.050893 17.507922]
  //   ImageToProbe (XML) = [-0.00157821 0.0785919 -0.00803285 15.3978; -0.0839128 0.00372697
  //     0.0153803 49.5705; 0.0159024 0.00714276 0.0803604 -8.63446]
  //   ImageToReference = P2R·I2P = [-0.0836294 0.0044896 0.0167292 -5.8992729; 0.0173115
  //     0.0110542 0.0795588 197.2509517; -0.001781 0.0780976 -0.0122228 32.9677508]
  // Spacing: |I2P column 0| = 0.0854209 mm, |column 1| = 0.0790038 mm. Translation: the last
  // column / 1000. Columns 0 and 1 normalised, a = (-0.979027, 0.202661, -0.020850) and
  // b = (0.056828, 0.139921, 0.988531), are 2.745° off perpendicular; turning each by half:
  // e0 = (-0.978508, 0.206191, 0.002836), e1 = (0.033400, 0.144901, 0.988882), e2 = e0 × e1.
  auto pose = reader.frame_pose(0);
  ASSERT_TRUE(pose.ok()) << pose.error().message;
  EXPECT_NEAR(pose_element(pose->image_to_reference_mm, 0), -0.0836294, 1e-6);
  EXPECT_NEAR(pose_element(pose->image_to_reference_mm, 7), 197.2509517, 1e-4);
  EXPECT_NEAR(pose->spacing_m[0], 0.0854209e-3, 1e-10);
  EXPECT_NEAR(pose->spacing_m[1], 0.0790038e-3, 1e-10);
  EXPECT_NEAR(pose->shear_deg, -2.745, 0.001);
  const glm::dmat4& m = pose->pose;
  const double expected[16] = {
      -0.978508, 0.033400, 0.203488,  -0.0058992729, 0.206191, 0.144901, 0.967724, 0.1972509517,
      0.002836,  0.988882, -0.148673, 0.0329677508,  0.0,      0.0,      0.0,      1.0};
  for (int i = 0; i < 16; ++i) {
    EXPECT_NEAR(pose_element(m, i), expected[i], i % 4 == 3 ? 1e-9 : 2e-6) << "pose[" << i << "]";
  }
}

TEST(PlusSequence, NwirePhantomHas97FramesAndNoneSkipped) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kNwire);
  const auto reader = open_or_die(shared_data_dir() / kNwire, shared_data_dir() / kNwireXml);
  EXPECT_EQ(reader.frame_count(), 97u);
  // Every frame's StylusToTrackerTransformStatus is INVALID: the stylus is not in the chain.
  EXPECT_EQ(reader.frame_fields(0).at("StylusToTrackerTransformStatus"), "INVALID");
  const ReadAll all = read_all(reader);
  EXPECT_EQ(all.report.accepted, 97u);
  EXPECT_EQ(all.report.skipped, 0u);
  EXPECT_DOUBLE_EQ(all.scans.front().timestamp_s, 345.627957);
  EXPECT_DOUBLE_EQ(all.scans.back().timestamp_s, 355.783014);
  EXPECT_EQ(all.scans[0].valid_rect(), (PixelRect{167, 62, 495, 488}));
}

// A copy of the spine sweep with the header text edited (the compressed data is unchanged).
std::filesystem::path edited_copy(const TempDir& dir, const std::string& from,
                                  const std::string& to, std::size_t cut_at = 0) {
  std::string bytes = read_file(shared_data_dir() / kSpine);
  if (!from.empty()) {
    const std::size_t at = bytes.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    bytes.replace(at, from.size(), to);
  }
  if (cut_at > 0) bytes.resize(cut_at);
  const auto file = dir / "copy.mha";
  write_file(file, bytes);
  return file;
}

TEST(PlusSequence, FramesWithInvalidTransformOrImageStatusAreSkippedAndCounted) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  TempDir dir;
  std::string bytes = read_file(shared_data_dir() / kSpine);
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"Seq_Frame0003_ProbeToTrackerTransformStatus = OK",
            "Seq_Frame0003_ProbeToTrackerTransformStatus = INVALID"},
           {"Seq_Frame0007_ImageStatus = OK", "Seq_Frame0007_ImageStatus = INVALID"},
           {"Seq_Frame0011_ReferenceToTrackerTransformStatus = OK",
            "Seq_Frame0011_ReferenceToTrackerTransformStatus = INVALID"}}) {
    const std::size_t at = bytes.find(from);
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, from.size(), to);
  }
  write_file(dir / "edited.mha", bytes);
  const auto reader = open_or_die(dir / "edited.mha", shared_data_dir() / kSpineXml);
  const ReadAll all = read_all(reader);
  EXPECT_EQ(all.report.accepted, 18u);
  EXPECT_EQ(all.report.skipped, 3u);
  ASSERT_EQ(all.report.problems.size(), 3u);
  EXPECT_THAT(all.report.problems[0],
              HasSubstr("frame 3: ProbeToTrackerTransformStatus is INVALID"));
  EXPECT_THAT(all.report.problems[1], HasSubstr("frame 7: ImageStatus is INVALID"));
  EXPECT_THAT(all.report.problems[2],
              HasSubstr("frame 11: ReferenceToTrackerTransformStatus is INVALID"));
  for (const Scan& scan : all.scans) {
    EXPECT_NE(scan.sequence, 3u);
    EXPECT_NE(scan.sequence, 7u);
  }
}

TEST(PlusSequence, TruncatedFileNamesTheByteAndFrameAndKeepsTheFramesBefore) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  TempDir dir;
  const std::size_t size = std::filesystem::file_size(shared_data_dir() / kSpine);
  const auto file = edited_copy(dir, "", "", size / 2);
  const auto reader = open_or_die(file, shared_data_dir() / kSpineXml);
  const ReadAll all = read_all(reader);
  ASSERT_EQ(all.report.problems.size(), 1u);
  const std::string& problem = all.report.problems[0];
  EXPECT_THAT(problem, HasSubstr("copy.mha: truncated at byte " + std::to_string(size / 2)));
  // About half of the 21 frames come before the cut.
  EXPECT_GE(all.report.accepted, 7u);
  EXPECT_LE(all.report.accepted, 14u);
  EXPECT_EQ(all.report.accepted + all.report.skipped, 21u);
  EXPECT_THAT(problem, HasSubstr("in frame " + std::to_string(all.report.accepted) + " of 21"));
  ASSERT_EQ(all.scans.size(), all.report.accepted);
  EXPECT_DOUBLE_EQ(all.scans[0].timestamp_s, 215.102186);
}

// A hand-written 3-frame, 4 × 3 sequence: frame k's pixel (u, v) = 10·k + u + 4·v.
std::string frame_fields(const char* separator) {
  std::string out;
  for (int k = 0; k < 3; ++k) {
    const std::string f = "Seq_Frame000" + std::to_string(k) + "_";
    out += f + "ProbeToTrackerTransform" + separator + "1 0 0 " + std::to_string(10 * k) +
           " 0 1 0 0 0 0 1 0 0 0 0 1\n";
    out += f + "ProbeToTrackerTransformStatus" + separator + (k == 1 ? "INVALID\n" : "OK\n");
    out += f + "ReferenceToTrackerTransform" + separator + "1 0 0 0 0 1 0 5 0 0 1 0 0 0 0 1\n";
    out += f + "Timestamp" + separator + std::to_string(1.5 + k) + "\n";
    out += f + "ImageStatus" + separator + "OK\n";
  }
  return out;
}

std::string pixels_of_three_frames() {
  std::string pixels;
  for (int k = 0; k < 3; ++k) {
    for (int v = 0; v < 3; ++v) {
      for (int u = 0; u < 4; ++u) pixels += static_cast<char>(10 * k + u + 4 * v);
    }
  }
  return pixels;
}

std::string gzip(const std::string& data) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, Z_BEST_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY),
            Z_OK);
  std::string out(deflateBound(&zs, data.size()) + 32, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

// ImageToProbe = 0.5 mm × 0.25 mm pixels, no rotation; clip rectangle and a fan.
std::filesystem::path write_calibration(const TempDir& dir, const std::string& fan) {
  const auto xml = dir / "calibration.xml";
  write_file(xml,
             "<PlusConfiguration version=\"2.1\">\n"
             "  <CoordinateDefinitions>\n"
             "    <Transform From=\"Image\" To=\"Probe\" Matrix=\"0.5 0 0 1  0 0.25 0 2  0 0 1 3  "
             "0 0 0 1\" />\n"
             "  </CoordinateDefinitions>\n"
             "  <VolumeReconstruction ClipRectangleOrigin=\"1 0\" ClipRectangleSize=\"3 3\" " +
                 fan + " />\n</PlusConfiguration>\n");
  return xml;
}

void expect_hand_written_frames(const std::filesystem::path& file,
                                const std::filesystem::path& xml) {
  const auto reader = open_or_die(file, xml);
  EXPECT_EQ(reader.frame_count(), 3u);
  const ReadAll all = read_all(reader);
  EXPECT_EQ(all.report.accepted, 2u);
  EXPECT_EQ(all.report.skipped, 1u);  // frame 1: INVALID probe transform
  ASSERT_EQ(all.scans.size(), 2u);
  const Scan& s = all.scans[1];  // frame 2
  EXPECT_EQ(s.sequence, 2u);
  EXPECT_DOUBLE_EQ(s.timestamp_s, 3.5);
  EXPECT_EQ(s.width, 4u);
  EXPECT_EQ(s.height, 3u);
  const auto& g = std::get<CartesianGeometry>(s.geometry);
  EXPECT_DOUBLE_EQ(g.spacing_m[0], 0.0005);
  EXPECT_DOUBLE_EQ(g.spacing_m[1], 0.00025);
  // ImageToReference = inverse(translate(0, 5, 0)) · translate(20, 0, 0) · I2P: pixel (0, 0)
  // at (1 + 20, 2 − 5, 3) mm.
  EXPECT_NEAR(s.pose[3][0], 0.021, 1e-12);
  EXPECT_NEAR(s.pose[3][1], -0.003, 1e-12);
  EXPECT_NEAR(s.pose[3][2], 0.003, 1e-12);
  EXPECT_EQ(s.valid_rect(), (PixelRect{1, 0, 3, 3}));
  EXPECT_EQ(s.pixels[0 + 4 * 2], 20 + 0 + 8);
  EXPECT_EQ(s.pixels[3 + 4 * 1], 20 + 3 + 4);
}

TEST(PlusSequence, RawMetaImageWithTheDataInside) {
  TempDir dir;
  write_file(dir / "seq.mha",
             "ObjectType = Image\nNDims = 3\nBinaryData = True\n"
             "BinaryDataByteOrderMSB = False\nCompressedData = False\n"
             "DimSize = 4 3 3\nElementType = MET_UCHAR\n" +
                 frame_fields(" = ") + "ElementDataFile = LOCAL\n" + pixels_of_three_frames());
  expect_hand_written_frames(dir / "seq.mha", write_calibration(dir, ""));
}

TEST(PlusSequence, MetaImageHeaderWithADataFileBeside) {
  TempDir dir;
  write_file(dir / "seq.raw", pixels_of_three_frames());
  write_file(dir / "seq.mhd",
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 3\n"
             "ElementType = MET_UCHAR\n" +
                 frame_fields(" = ") + "ElementDataFile = seq.raw\n");
  expect_hand_written_frames(dir / "seq.mhd", write_calibration(dir, ""));
}

TEST(PlusSequence, NrrdWithKeyValuePairsRawAndGzip) {
  TempDir dir;
  const std::string header =
      "NRRD0004\n# PLUS sequence\ntype: uint8\ndimension: 3\n"
      "sizes: 4 3 3\nkinds: domain domain list\nendian: little\n";
  write_file(dir / "raw.nrrd",
             header + "encoding: raw\n" + frame_fields(":=") + "\n" + pixels_of_three_frames());
  expect_hand_written_frames(dir / "raw.nrrd", write_calibration(dir, ""));
  write_file(dir / "gz.nrrd", header + "encoding: gzip\n" + frame_fields(":=") + "\n" +
                                  gzip(pixels_of_three_frames()));
  expect_hand_written_frames(dir / "gz.nrrd", write_calibration(dir, ""));
}

TEST(PlusSequence, FanParametersClearThePixelsOutsideTheFan) {
  TempDir dir;
  write_file(dir / "seq.mha",
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 3\n"
             "ElementType = MET_UCHAR\n" +
                 frame_fields(" = ") + "ElementDataFile = LOCAL\n" + pixels_of_three_frames());
  // Fan from pixel (1.5, 0) straight down (+y), ±30°, radius 0 to 2.2 pixels; the angle of
  // pixel (u, v) is atan2(u − 1.5, v).
  const auto xml = write_calibration(
      dir,
      "FanAnglesDeg=\"-30 30\" FanOriginPixel=\"1.5 0\" FanRadiusStartPixel=\"0\" "
      "FanRadiusStopPixel=\"2.2\"");
  const auto reader = open_or_die(dir / "seq.mha", xml);
  const ReadAll all = read_all(reader);
  ASSERT_EQ(all.scans.size(), 2u);
  const Scan& s = all.scans[0];
  auto at = [&](int u, int v) { return s.pixels[static_cast<std::size_t>(u + 4 * v)]; };
  EXPECT_EQ(at(1, 1), 1 + 4);  // atan2(−0.5, 1) = −26.6°: inside
  EXPECT_EQ(at(2, 2), 2 + 8);  // atan2(0.5, 2) = 14.0°, radius 2.06: inside
  EXPECT_EQ(at(3, 1), 0);      // 56.3°: outside, cleared
  EXPECT_EQ(at(3, 2), 0);      // 36.9°: outside
  EXPECT_EQ(at(0, 0), 0);      // −90°: outside
  // The valid extent is the clip rectangle (1, 0, 3, 3) narrowed to the fan's pixels.
  EXPECT_EQ(s.valid_rect().x, 1u);
  EXPECT_LE(s.valid_rect().x + s.valid_rect().width, 3u);
}

TEST(PlusSequence, HeaderProblemsNameTheFileAndWhatIsAccepted) {
  TempDir dir;
  write_file(dir / "bad.mha",
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 3\n"
             "ElementType = MET_DOUBLE\nElementDataFile = LOCAL\n");
  auto bad = PlusSequenceReader::open(dir / "bad.mha");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.error().message, HasSubstr("bad.mha: ElementType is \"MET_DOUBLE\" (accepted:"));
  write_file(dir / "endless.mha", "ObjectType = Image\nNDims = 3\n");
  auto endless = PlusSequenceReader::open(dir / "endless.mha");
  ASSERT_FALSE(endless.ok());
  EXPECT_THAT(endless.error().message, HasSubstr("no ElementDataFile line"));
  write_file(dir / "bad.xml", "<PlusConfiguration><CoordinateDefinitions/></PlusConfiguration>");
  auto xml = read_plus_calibration(dir / "bad.xml");
  ASSERT_FALSE(xml.ok());
  EXPECT_THAT(xml.error().message, HasSubstr("bad.xml: no <CoordinateDefinitions><Transform"));
}

// Found by fuzz_plus_sequence: a frame number longer than a size holds threw out of the
// reader (std::stoul's out_of_range) and would have ended a replaying daemon.
TEST(PlusSequence, AFrameNumberTooLongForASizeIsAPlainFieldNotACrash) {
  TempDir dir;
  write_file(dir / "long.mha",
             "ObjectType = Image\nNDims = 3\nBinaryData = True\n"
             "BinaryDataByteOrderMSB = False\nCompressedData = False\n"
             "DimSize = 4 3 3\nElementType = MET_UCHAR\n" +
                 frame_fields(" = ") +
                 "Seq_Frame123456789012345678901234567890_ImageStatus = OK\n"
                 "ElementDataFile = LOCAL\n" +
                 pixels_of_three_frames());
  const auto reader = open_or_die(dir / "long.mha", write_calibration(dir, ""));
  EXPECT_EQ(reader.frame_count(), 3u);  // the three real frames, nothing for the long one
}

// Found by fuzz_plus_sequence: a DimSize beyond 32 bits was converted to the image size
// (undefined behaviour); it is an error naming the size.
TEST(PlusSequence, ADimSizeBeyondWhatASideHoldsIsAnError) {
  TempDir dir;
  write_file(dir / "huge.mha",
             "ObjectType = Image\nNDims = 3\nDimSize = 1e66 3 3\nElementType = MET_UCHAR\n"
             "ElementDataFile = LOCAL\n");
  const auto huge = PlusSequenceReader::open(dir / "huge.mha");
  ASSERT_FALSE(huge.ok());
  EXPECT_THAT(huge.error().message, HasSubstr("huge.mha: DimSize 1e+66 3 3 is beyond"));
}

// Found by fuzz_plus_sequence: a CompressedDataSize of 3.8e133 was converted to a byte count
// (undefined behaviour); it, and a HeaderSize as large, is an error naming the field.
TEST(PlusSequence, AByteCountBeyondWhatADoubleHoldsExactlyIsAnError) {
  TempDir dir;
  write_file(dir / "zipped.mha",
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 3\nElementType = MET_UCHAR\n"
             "CompressedData = True\nCompressedDataSize = 3.8e133\nElementDataFile = LOCAL\n");
  const auto zipped = PlusSequenceReader::open(dir / "zipped.mha");
  ASSERT_FALSE(zipped.ok());
  EXPECT_THAT(zipped.error().message,
              HasSubstr("zipped.mha: CompressedDataSize 3.8e+133 is beyond"));
  write_file(dir / "seq.raw", pixels_of_three_frames());
  write_file(dir / "skip.mhd",
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 3\nElementType = MET_UCHAR\n"
             "HeaderSize = 1e20\nElementDataFile = seq.raw\n");
  const auto skip = PlusSequenceReader::open(dir / "skip.mhd");
  ASSERT_FALSE(skip.ok());
  EXPECT_THAT(skip.error().message, HasSubstr("skip.mhd: HeaderSize 1e+20 is beyond"));
}

TEST(Recording, OpensEachKindOfInputByWhatItIs) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  RecordingOptions options;
  options.calibration = shared_data_dir() / kSpineXml;
  auto plus = open_recording(shared_data_dir() / kSpine, options);
  ASSERT_TRUE(plus.ok()) << plus.error().message;
  EXPECT_EQ(plus->format(), RecordingFormat::PlusSequence);
  EXPECT_EQ(plus->scan_count(), 21u);
  auto kmall = open_recording(shared_data_dir() / "sonar/kmall/em2040-tampa-bay.kmall");
  ASSERT_TRUE(kmall.ok()) << kmall.error().message;
  EXPECT_EQ(kmall->format(), RecordingFormat::Kmall);
  EXPECT_EQ(kmall->scan_count(), 6u);
  std::size_t scans = 0;
  const SurveyReadReport report = kmall->read([&](Scan&&) { ++scans; });
  EXPECT_EQ(scans, 6u);
  EXPECT_EQ(report.accepted, 6u);
  auto wrong = open_recording(shared_data_dir() / "ultrasound/LICENSE-PlusLibData");
  ASSERT_FALSE(wrong.ok());
  EXPECT_THAT(wrong.error().message, HasSubstr("not a recording this build reads"));
  auto misplaced =
      open_recording(shared_data_dir() / "sonar/kmall/em2040-tampa-bay.kmall", options);
  ASSERT_FALSE(misplaced.ok());
  EXPECT_THAT(misplaced.error().message, HasSubstr("belongs to a PLUS sequence file"));
}

}  // namespace
}  // namespace echoslice::io
