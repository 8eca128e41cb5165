#include "echoslice/io/sources/igtl_client.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <igtlClientSocket.h>
#include <igtlImageMessage.h>
#include <igtlMessageHeader.h>
#include <igtlTimeStamp.h>
#include <igtlTransformMessage.h>
#include <igtl_header.h>
#include <igtl_image.h>
#include <igtl_transform.h>
#include <igtl_util.h>
#include <sys/socket.h>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "echoslice/io/recordings/plus_sequence.hpp"
#include "echoslice/io/sources/source_thread.hpp"

namespace echoslice::io {

namespace {

// OpenIGTLink 1.11's sockets block and offer no way to cancel a recv() or connect() from
// another thread, and their descriptor is protected. This subclass creates and connects the
// descriptor itself (with the library's own CreateSocket and Connect) so that the owner can
// learn it before connect() blocks, and shutdown() it from stop(): that wakes a blocked
// recv() (it returns 0) and aborts a connect() still in SYN_SENT. A receive timeout would not
// do: igtl::Socket::Receive drops the bytes of a partly read message when it times out.
class InterruptibleSocket final : public igtl::ClientSocket {
 public:
  using Self = InterruptibleSocket;
  using Pointer = igtl::SmartPointer<Self>;
  igtlTypeMacro(InterruptibleSocket, igtl::ClientSocket) igtlNewMacro(InterruptibleSocket)

      // Creates the descriptor and hands it to `publish` before connecting; `publish` returns false
      // to give up (stopping). Returns 0 once connected, else the errno of the failure.
      template <class Publish>
      int connect_to(const std::string& host, std::uint16_t port, Publish&& publish) {
    const int fd = CreateSocket();
    if (fd < 0) return errno != 0 ? errno : EBADF;
    m_SocketDescriptor = fd;
    if (!publish(fd)) return ECANCELED;
    errno = 0;
    if (Connect(fd, host.c_str(), port) != 0) return errno != 0 ? errno : ECONNREFUSED;
    return 0;
  }

 private:
  InterruptibleSocket() = default;
  ~InterruptibleSocket() override = default;
};

std::optional<PixelFormat> igtl_pixel_format(int scalar_type) {
  switch (scalar_type) {
    case igtl::ImageMessage::TYPE_UINT8:
      return PixelFormat::U8;
    case igtl::ImageMessage::TYPE_UINT16:
      return PixelFormat::U16;
    case igtl::ImageMessage::TYPE_FLOAT32:
      return PixelFormat::F32;
    default:
      return std::nullopt;
  }
}

void swap_in_place(std::vector<std::uint8_t>& bytes, std::size_t element) {
  for (std::size_t i = 0; i + element <= bytes.size(); i += element) {
    std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(i),
                 bytes.begin() + static_cast<std::ptrdiff_t>(i + element));
  }
}

// IGTL matrices are row-major float32, [row][column].
glm::dmat4 to_dmat4(const igtl::Matrix4x4& m) {
  glm::dmat4 out(1.0);
  for (int row = 0; row < 4; ++row) {
    for (int col = 0; col < 4; ++col) out[col][row] = static_cast<double>(m[row][col]);
  }
  return out;
}

struct Transform {
  double timestamp_s = 0.0;
  glm::dmat4 image_to_reference_mm{1.0};
};

constexpr std::size_t kTransformHistory = 512;

}  // namespace

struct IgtlScanClient::Impl {
  IgtlClientOptions options;
  ScanQueue& queue;
  std::function<void(const Rejected&)> on_rejected;
  SourceCounters counters;
  std::atomic<std::uint64_t> skipped{0};
  std::atomic<bool> is_connected{false};

  mutable std::mutex mutex;  // guards fd and last_error; wake waits on it
  std::condition_variable wake;
  int fd = -1;  // the IO thread's socket, for stop() to shut down
  std::string last_error;

  SourceThread thread;  // its token ends a push blocked on a full queue

  // IO thread only.
  std::uint64_t sequence = 0;
  std::uint64_t stream_offset = 0;
  std::deque<Transform> transforms;
  std::vector<std::uint8_t> scratch;

  Impl(IgtlClientOptions o, ScanQueue& q, std::function<void(const Rejected&)> report)
      : options(std::move(o)), queue(q), on_rejected(std::move(report)) {}

  bool stopping() const { return thread.stop_requested(); }

  std::string peer() const { return fmt::format("{}:{}", options.host, options.port); }

  void set_error(std::string message) {
    std::lock_guard lock(mutex);
    last_error = std::move(message);
  }

  void reject(Rejected r) {
    set_error(r.message);
    if (on_rejected) on_rejected(r);  // reported before counted: a counter seen, its report made
    counters.count_rejection(r.reason);
  }

  // One message the stream held: what it was, for rejection messages.
  struct Message {
    std::string type;
    std::string device;
    double timestamp_s = 0.0;
    std::uint64_t offset = 0;  // stream byte of its header
    std::uint64_t bytes = 0;   // header and body
    std::uint64_t crc = 0;     // the header's CRC-64 of the body
    std::string where;
  };

  void reject(const Message& m, FrameRejection reason, const std::string& what) {
    reject(Rejected{reason, fmt::format("{}: {}", m.where, what), m.offset, m.bytes});
  }

  bool receive(igtl::Socket& socket, void* data, int bytes) {
    if (bytes == 0) return true;
    if (socket.Receive(data, bytes) != bytes) return false;
    counters.bytes.fetch_add(static_cast<std::uint64_t>(bytes));
    stream_offset += static_cast<std::uint64_t>(bytes);
    return true;
  }

  bool skip(igtl::Socket& socket, std::uint64_t bytes) {
    scratch.resize(64 * 1024);
    while (bytes > 0) {
      const auto piece = static_cast<int>(std::min<std::uint64_t>(bytes, scratch.size()));
      if (!receive(socket, scratch.data(), piece)) return false;
      bytes -= static_cast<std::uint64_t>(piece);
    }
    return true;
  }

  void run() {
    while (!stopping()) {
      auto socket = InterruptibleSocket::New();
      const int error = socket->connect_to(options.host, options.port, [this](int d) {
        std::lock_guard lock(mutex);
        if (stopping()) return false;
        fd = d;
        return true;
      });
      if (error == 0 && !stopping()) {
        counters.connections.fetch_add(1);
        stream_offset = 0;
        transforms.clear();  // a server that comes back may run another clock
        is_connected.store(true);
        const std::string why = receive_messages(*socket);
        is_connected.store(false);
        if (!stopping()) set_error(fmt::format("{}: {}", peer(), why));
      } else if (!stopping()) {
        set_error(fmt::format("cannot connect to {}: {}", peer(), std::strerror(error)));
      }
      {
        std::lock_guard lock(mutex);
        fd = -1;  // before closing: stop() must not shut down a descriptor number reused
      }
      socket->CloseSocket();
      std::unique_lock lock(mutex);
      wake.wait_for(lock, options.reconnect_interval, [this] { return stopping(); });
    }
  }

  // Reads messages until the connection ends; returns why it ended.
  std::string receive_messages(igtl::Socket& socket) {
    while (!stopping()) {
      igtl::MessageHeader::Pointer header = igtl::MessageHeader::New();
      header->InitPack();
      Message m;
      m.offset = stream_offset;
      if (!receive(socket, header->GetPackPointer(), header->GetPackSize())) {
        return "the server closed the connection";
      }
      igtl_header raw;
      std::memcpy(&raw, header->GetPackPointer(), IGTL_HEADER_SIZE);
      igtl_header_convert_byte_order(&raw);
      // Copied out: the struct is packed, and its fields must not be bound to references.
      const std::uint64_t body_size = raw.body_size;
      const unsigned version = raw.version;
      header->Unpack();
      m.type = header->GetDeviceType();
      m.device = header->GetDeviceName();
      igtl::TimeStamp::Pointer stamp = igtl::TimeStamp::New();
      header->GetTimeStamp(stamp);
      m.timestamp_s = stamp->GetTimeStamp();
      m.bytes = IGTL_HEADER_SIZE + body_size;
      m.crc = raw.crc;
      m.where = fmt::format("igtl {} stream byte {}: {} message of device \"{}\" stamped {:.6f} s",
                            peer(), m.offset, m.type, m.device, m.timestamp_s);
      // The library sizes its buffers in int.
      constexpr std::uint64_t kLargestBody = INT_MAX - IGTL_HEADER_SIZE;
      if (body_size > std::min<std::uint64_t>(options.max_message_bytes, kLargestBody)) {
        const std::string what = fmt::format(
            "body of {} bytes is beyond the limit of {} (not trusted: the "
            "connection is dropped and made again)",
            body_size, std::min<std::uint64_t>(options.max_message_bytes, kLargestBody));
        reject(m, FrameRejection::Unreadable, what);
        return fmt::format("dropped the connection: stream byte {}: {}", m.offset, what);
      }
      if (version != 1) {
        reject(m, FrameRejection::Unreadable,
               fmt::format("header version {} (accepted: 1; a PlusServer built with "
                           "OpenIGTLink 3 must send version 1 headers to this client)",
                           version));
        if (!skip(socket, body_size)) return "the server closed the connection in a message";
        continue;
      }
      const bool image =
          m.type == "IMAGE" && (options.image_device.empty() || m.device == options.image_device);
      const bool transform = m.type == "TRANSFORM" && !options.transform_device.empty() &&
                             m.device == options.transform_device;
      if (!image && !transform) {
        if (!skip(socket, body_size)) return "the server closed the connection in a message";
        skipped.fetch_add(1);
        continue;
      }
      igtl::MessageBase::Pointer body;
      if (image) {
        body = igtl::ImageMessage::New();
      } else {
        body = igtl::TransformMessage::New();
      }
      body->SetMessageHeader(header);
      body->AllocatePack();
      if (!receive(socket, body->GetPackBodyPointer(), body->GetPackBodySize())) {
        reject(m, FrameRejection::Truncated,
               fmt::format("the connection ended inside its {}-byte body", body_size));
        return "the server closed the connection in a message";
      }
      if (image) {
        take_image(dynamic_cast<igtl::ImageMessage&>(*body), m);
      } else {
        take_transform(dynamic_cast<igtl::TransformMessage&>(*body), m);
      }
    }
    return "stopped";
  }

  // Unpacks with the CRC check; false (rejected, naming both CRCs) when it fails.
  bool unpack(igtl::MessageBase& message, const Message& m) {
    if (message.Unpack(1) & igtl::MessageHeader::UNPACK_BODY) return true;
    const auto size = static_cast<igtl_uint64>(message.GetPackBodySize());
    const igtl_uint64 crc =
        crc64(static_cast<unsigned char*>(message.GetPackBodyPointer()), size, 0);
    reject(m, FrameRejection::Unreadable,
           fmt::format("CRC-64 of the body is {:#018x}, the header says {:#018x} (skipped)", crc,
                       m.crc));
    return false;
  }

  void take_transform(igtl::TransformMessage& message, const Message& m) {
    if (message.GetPackBodySize() < IGTL_TRANSFORM_SIZE) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("body of {} bytes (a TRANSFORM body is {})", message.GetPackBodySize(),
                         IGTL_TRANSFORM_SIZE));
      return;
    }
    if (!unpack(message, m)) return;
    igtl::Matrix4x4 matrix;
    message.GetMatrix(matrix);
    transforms.push_back(Transform{m.timestamp_s, to_dmat4(matrix)});
    if (transforms.size() > kTransformHistory) transforms.pop_front();
  }

  // The TRANSFORM that poses an image stamped `t`: the newest at or before it.
  std::optional<glm::dmat4> transform_at(double t, const Message& m) {
    auto it = std::find_if(transforms.rbegin(), transforms.rend(),
                           [t](const Transform& x) { return x.timestamp_s <= t; });
    if (it == transforms.rend()) {
      reject(m, FrameRejection::InvalidScan,
             fmt::format("no TRANSFORM of device \"{}\" stamped at or before it (the server "
                         "must send a frame's TRANSFORM before its IMAGE)",
                         options.transform_device));
      return std::nullopt;
    }
    if (t - it->timestamp_s > options.max_transform_age_s) {
      reject(
          m, FrameRejection::InvalidScan,
          fmt::format("the newest TRANSFORM of device \"{}\" before it is {:.3f} s older "
                      "(at most {} s)",
                      options.transform_device, t - it->timestamp_s, options.max_transform_age_s));
      return std::nullopt;
    }
    const glm::dmat4 pose = it->image_to_reference_mm;
    // Images come in time order, so transforms before this one will not be needed again.
    transforms.erase(transforms.begin(), it.base() - 1);
    return pose;
  }

  void take_image(igtl::ImageMessage& message, const Message& m) {
    // UnpackBody reads the image header without checking the body holds it.
    if (message.GetPackBodySize() < IGTL_IMAGE_HEADER_SIZE) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("body of {} bytes is shorter than the {}-byte IMAGE header",
                         message.GetPackBodySize(), IGTL_IMAGE_HEADER_SIZE));
      return;
    }
    if (!unpack(message, m)) return;
    int size[3] = {0, 0, 0};
    int sub_size[3] = {0, 0, 0};
    int sub_offset[3] = {0, 0, 0};
    message.GetDimensions(size);
    message.GetSubVolume(sub_size, sub_offset);
    if (size[0] < 1 || size[1] < 1 || size[2] < 1) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("dimensions {} × {} × {} (each must be at least 1)", size[0], size[1],
                         size[2]));
      return;
    }
    if (size[2] != 1) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("a 3D image of {} × {} × {} (only 2D images are read: the third "
                         "dimension must be 1)",
                         size[0], size[1], size[2]));
      return;
    }
    if (sub_size[0] != size[0] || sub_size[1] != size[1] || sub_size[2] != size[2] ||
        sub_offset[0] != 0 || sub_offset[1] != 0 || sub_offset[2] != 0) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("a sub-volume {} × {} × {} at ({}, {}, {}) of a {} × {} × {} image "
                         "(only whole images are read)",
                         sub_size[0], sub_size[1], sub_size[2], sub_offset[0], sub_offset[1],
                         sub_offset[2], size[0], size[1], size[2]));
      return;
    }
    if (message.GetNumComponents() != 1) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("{} components a pixel (only 1 is read)", message.GetNumComponents()));
      return;
    }
    const auto format = igtl_pixel_format(message.GetScalarType());
    if (!format) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("scalar type {} (accepted: uint8 (3), uint16 (5), float32 (10))",
                         message.GetScalarType()));
      return;
    }
    const auto width = static_cast<std::uint32_t>(size[0]);
    const auto height = static_cast<std::uint32_t>(size[1]);
    const std::uint64_t pixel_bytes =
        static_cast<std::uint64_t>(width) * height * bytes_per_pixel(*format);
    const auto body_bytes = static_cast<std::uint64_t>(message.GetPackBodySize());
    if (body_bytes < IGTL_IMAGE_HEADER_SIZE + pixel_bytes) {
      reject(m, FrameRejection::Unreadable,
             fmt::format("body of {} bytes; the {}-byte image header and {} × {} pixels of {} "
                         "need {}",
                         body_bytes, IGTL_IMAGE_HEADER_SIZE, width, height, to_string(*format),
                         IGTL_IMAGE_HEADER_SIZE + pixel_bytes));
      return;
    }

    glm::dmat4 image_to_reference_mm(1.0);
    if (options.transform_device.empty()) {
      // The library splits the matrix into unit normals and spacing, and its translation is the
      // image centre (OpenIGTLink's convention): the point between the first and last pixel
      // centres. PLUS's image coordinates put pixel (0, 0)'s centre at the origin.
      igtl::Matrix4x4 matrix;
      float spacing[3] = {1.0f, 1.0f, 1.0f};
      message.GetMatrix(matrix);
      message.GetSpacing(spacing);
      const glm::dmat4 normals = to_dmat4(matrix);
      for (int col = 0; col < 3; ++col) {
        image_to_reference_mm[col] = normals[col] * static_cast<double>(spacing[col]);
        image_to_reference_mm[col][3] = 0.0;
      }
      const glm::dvec4 centre = normals[3];
      image_to_reference_mm[3] =
          centre - 0.5 * (static_cast<double>(width) - 1.0) * image_to_reference_mm[0] -
          0.5 * (static_cast<double>(height) - 1.0) * image_to_reference_mm[1];
      image_to_reference_mm[3][3] = 1.0;
    } else {
      auto pose = transform_at(m.timestamp_s, m);
      if (!pose) return;
      image_to_reference_mm = *pose;
    }

    const double axis_x_mm = glm::length(glm::dvec3(image_to_reference_mm[0]));
    const double axis_y_mm = glm::length(glm::dvec3(image_to_reference_mm[1]));
    if (!(axis_x_mm > 0.0 && axis_y_mm > 0.0 && std::isfinite(axis_x_mm + axis_y_mm))) {
      reject(m, FrameRejection::InvalidScan,
             fmt::format("pixel spacing {} × {} mm from the {} (must be positive and finite)",
                         axis_x_mm, axis_y_mm,
                         options.transform_device.empty() ? "IMAGE matrix" : "TRANSFORM"));
      return;
    }
    // The same split as the PLUS sequence reader's: a rigid pose in metres and the lengths of
    // the image axes as the pixel spacing.
    const PlusFramePose frame = plus_frame_pose(glm::dmat4(1.0), image_to_reference_mm);
    Scan scan;
    scan.timestamp_s = m.timestamp_s;
    scan.pose = frame.pose;
    scan.geometry =
        CartesianGeometry{frame.spacing_m, {-0.5 * frame.spacing_m[0], -0.5 * frame.spacing_m[1]}};
    scan.pixel_format = *format;
    scan.width = width;
    scan.height = height;
    const auto* pixels = static_cast<const std::uint8_t*>(message.GetScalarPointer());
    scan.pixels.assign(pixels, pixels + pixel_bytes);
    const bool big = message.GetEndian() == igtl::ImageMessage::ENDIAN_BIG;
    if (big != (std::endian::native == std::endian::big) && bytes_per_pixel(*format) > 1) {
      swap_in_place(scan.pixels, bytes_per_pixel(*format));
    }
    scan.valid_extent = options.valid_extent;
    scan.metadata.modality = options.modality;
    if (auto problems = validate_scan(scan, options.limits); !problems.empty()) {
      std::string what = problems.front().message;
      if (problems.size() > 1) what += fmt::format(" (and {} more)", problems.size() - 1);
      reject(m, FrameRejection::InvalidScan, what);
      return;
    }
    scan.sequence = sequence;
    // Counted before the hand-over, so whoever takes the scan sees it counted.
    counters.accepted.fetch_add(1);
    if (queue.push(std::move(scan), thread.token())) {
      ++sequence;
    } else {
      counters.accepted.fetch_sub(1);  // shutting down: not handed over
    }
  }
};

IgtlScanClient::IgtlScanClient(IgtlClientOptions options, ScanQueue& queue,
                               std::function<void(const Rejected&)> on_rejected)
    : impl_(std::make_unique<Impl>(std::move(options), queue, std::move(on_rejected))) {
  // A thread of its own, not a shared io_context: OpenIGTLink 1.11 has only blocking calls
  // (connect, recv of whole messages), so the thread blocks in them and stop() wakes it.
  impl_->thread.start([this](std::stop_token) { impl_->run(); },
                      [impl = impl_.get()] {
                        {
                          std::lock_guard lock(impl->mutex);
                          // Wakes a blocked recv or connect.
                          if (impl->fd >= 0) ::shutdown(impl->fd, SHUT_RDWR);
                        }
                        impl->wake.notify_all();  // and the wait before a reconnection
                      });
}

IgtlScanClient::~IgtlScanClient() { stop(); }

void IgtlScanClient::stop() { impl_->thread.stop(); }

std::string IgtlScanClient::description() const {
  const IgtlClientOptions& o = impl_->options;
  std::string text = fmt::format("igtl client {} image {}", impl_->peer(),
                                 o.image_device.empty() ? "(any)" : o.image_device);
  if (!o.transform_device.empty()) text += fmt::format(" pose {}", o.transform_device);
  return text;
}

const SourceCounters& IgtlScanClient::counters() const { return impl_->counters; }

bool IgtlScanClient::connected() const { return impl_->is_connected.load(); }

std::string IgtlScanClient::state() const {
  return fmt::format("{} {}", connected() ? "connected to" : "connecting to", impl_->peer());
}

std::string IgtlScanClient::last_error() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->last_error;
}

std::uint64_t IgtlScanClient::messages_skipped() const { return impl_->skipped.load(); }

}  // namespace echoslice::io
