#pragma once
// A PlusServer stand-in for tests, built on the same OpenIGTLink library as the client: the
// frames of the spine phantom sweep (../shared/data) packed as PlusServer packs them, and a
// server socket on loopback. Used by the io tests of the client and by the daemon's tests.

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <igtlImageMessage.h>
#include <igtlServerSocket.h>
#include <igtlTransformMessage.h>
#include <sys/socket.h>
#include <glm/mat4x4.hpp>

#include "echoslice/io/recordings/plus_calibration.hpp"
#include "echoslice/io/recordings/plus_sequence.hpp"
#include "fixtures/shared_data.hpp"

namespace echoslice::testing::igtl_server {

using namespace echoslice::io;

inline const std::string kSpine = "ultrasound/SpinePhantomFreehand.igs.mha";
inline const std::string kSpineXml =
    "ultrasound/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml";
inline constexpr std::size_t kFrames = 20;

// A frame as the PLUS reader gives it, with the ImageToReference (pixels → mm) it came from.
struct Frame {
  Scan scan;
  glm::dmat4 image_to_reference_mm{1.0};
};

// The first kFrames frames of the spine sweep, read once.
inline const std::vector<Frame>& spine_frames() {
  static const std::vector<Frame> frames = [] {
    std::vector<Frame> out;
    auto calibration = read_plus_calibration(shared_data_dir() / kSpineXml);
    EXPECT_TRUE(calibration.ok()) << calibration.error().message;
    auto reader = PlusSequenceReader::open(shared_data_dir() / kSpine, calibration.value());
    EXPECT_TRUE(reader.ok()) << reader.error().message;
    reader->read([&](Scan&& scan) {
      if (out.size() >= kFrames) return;
      auto pose = reader->frame_pose(scan.sequence);
      EXPECT_TRUE(pose.ok());
      out.push_back(Frame{std::move(scan), pose->image_to_reference_mm});
    });
    return out;
  }();
  return frames;
}

#define REQUIRE_SPINE()                                         \
  do {                                                          \
    ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);                      \
    ECHOSLICE_REQUIRE_SHARED_DATA(kSpineXml);                   \
    ASSERT_GE(spine_frames().size(), kFrames) << "frames read"; \
  } while (0)

inline igtl::TimeStamp::Pointer stamp(double t) {
  igtl::TimeStamp::Pointer ts = igtl::TimeStamp::New();
  ts->SetTime(t);
  return ts;
}

// IMAGE as PlusServer's vtkPlusIgtlMessageCommon::PackImageMessage makes it: the video frame's
// spacing (1, 1, 1), ImageToReference's columns as the "normals" (the pixel scale in them), the
// translation moved from pixel (0, 0)'s centre to the image centre ((size − 1)/2 pixels in).
inline igtl::ImageMessage::Pointer image_message(const Frame& frame, bool embed_pose = true,
                                                 const std::string& device = "Image_Reference") {
  const Scan& scan = frame.scan;
  igtl::ImageMessage::Pointer message = igtl::ImageMessage::New();
  message->SetDeviceName(device.c_str());
  message->SetDimensions(static_cast<int>(scan.width), static_cast<int>(scan.height), 1);
  message->SetSpacing(1.0f, 1.0f, 1.0f);
  message->SetScalarType(igtl::ImageMessage::TYPE_UINT8);
  message->SetEndian(igtl::ImageMessage::ENDIAN_LITTLE);
  message->AllocateScalars();
  std::memcpy(message->GetScalarPointer(), scan.pixels.data(), scan.pixels.size());
  igtl::Matrix4x4 matrix;
  igtl::IdentityMatrix(matrix);
  if (embed_pose) {
    const glm::dmat4& m = frame.image_to_reference_mm;
    const glm::dvec4 centre =
        m[3] + 0.5 * (scan.width - 1.0) * m[0] + 0.5 * (scan.height - 1.0) * m[1];
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) matrix[row][col] = static_cast<float>(m[col][row]);
      matrix[row][3] = static_cast<float>(centre[row]);
    }
  }
  message->SetMatrix(matrix);
  igtl::TimeStamp::Pointer ts = stamp(scan.timestamp_s);
  message->SetTimeStamp(ts);
  message->Pack();
  return message;
}

inline igtl::TransformMessage::Pointer transform_message(const glm::dmat4& m, double t,
                                                         const std::string& device) {
  igtl::TransformMessage::Pointer message = igtl::TransformMessage::New();
  message->SetDeviceName(device.c_str());
  igtl::Matrix4x4 matrix;
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) matrix[row][col] = static_cast<float>(m[col][row]);
  }
  message->SetMatrix(matrix);
  igtl::TimeStamp::Pointer ts = stamp(t);
  message->SetTimeStamp(ts);
  message->Pack();
  return message;
}

inline void send(igtl::Socket& socket, igtl::MessageBase& message) {
  ASSERT_EQ(socket.Send(message.GetPackPointer(), message.GetPackSize()), 1);
}

// Debian's OpenIGTLink 1.11 binds a server socket without SO_REUSEADDR, so a server restarted
// on the port of a connection it closed (now in TIME_WAIT) could not listen again for a minute;
// PlusServer can. This does what CreateServer does, with the option set first.
class ReusableServerSocket final : public igtl::ServerSocket {
 public:
  using Self = ReusableServerSocket;
  using Pointer = igtl::SmartPointer<Self>;
  igtlTypeMacro(ReusableServerSocket, igtl::ServerSocket) igtlNewMacro(ReusableServerSocket)

      bool listen_on(int port) {
    m_SocketDescriptor = CreateSocket();
    if (m_SocketDescriptor < 0) return false;
    const int on = 1;
    setsockopt(m_SocketDescriptor, SOL_SOCKET, SO_REUSEADDR, &on, sizeof(on));
    if (BindSocket(m_SocketDescriptor, port) != 0 || Listen(m_SocketDescriptor) != 0) {
      CloseSocket();
      return false;
    }
    return true;
  }

 private:
  ReusableServerSocket() = default;
  ~ReusableServerSocket() override = default;
};

class TestServer {
 public:
  explicit TestServer(int port = 0) : socket_(ReusableServerSocket::New()) {
    ok_ = socket_->listen_on(port);
    port_ = socket_->GetServerPort();
  }
  ~TestServer() { socket_->CloseSocket(); }
  bool ok() const { return ok_; }
  std::uint16_t port() const { return static_cast<std::uint16_t>(port_); }
  igtl::ClientSocket::Pointer accept() { return socket_->WaitForConnection(10000); }

 private:
  ReusableServerSocket::Pointer socket_;
  bool ok_ = false;
  int port_ = 0;
};

}  // namespace echoslice::testing::igtl_server
