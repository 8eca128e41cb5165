#include "echoslice/daemon/serve/frame_stream_server.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <boost/beast/core/tcp_stream.hpp>

#include "echoslice/daemon/serve/encoded_frames.hpp"
#include "echoslice/daemon/serve/frame_stream_protocol.hpp"
#include "echoslice/io/net/accept_loop.hpp"

namespace echoslice::daemon {

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
using asio::ip::tcp;
using boost::system::error_code;

// A frame must be taken within this, or the client is taken to be gone (as for HTTP parts).
constexpr auto kWriteTimeout = std::chrono::seconds(30);
constexpr auto kDrainTimeout = std::chrono::seconds(5);  // closing: the client's last bytes
// One thread: a client's writes never block it, and encoding runs on EncodedFrames' workers.
constexpr int kThreads = 1;
constexpr std::string_view kServerText = "echosliced frame stream";

}  // namespace

struct FrameStreamServer::Impl {
  const FrameStreamConfig config;
  LatestFrame& frames;

  // Declared before the io_context: the sessions it still owns when destroyed count
  // themselves out here.
  std::atomic<std::uint32_t> clients{0};
  std::atomic<std::uint32_t> refusing{0};  // refusals still being written or drained
  std::atomic<std::uint64_t> refused_clients{0};
  std::atomic<std::uint64_t> bad_commands{0};
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> bytes_sent{0};
  std::uint16_t port = 0;

  asio::io_context context{kThreads};
  tcp::acceptor acceptor{asio::make_strand(context)};
  asio::steady_timer accept_pause{acceptor.get_executor()};
  io::AcceptFailures accept_failures{
      "frame stream", {}, [](const std::string& line) { spdlog::warn("{}", line); }};
  std::thread thread;
  // After the io_context: their waiting handlers own sessions, whose sockets need it. Each
  // encodes only while some client waits for its format.
  EncodedFrames jpeg;
  EncodedFrames rgba;

  Impl(const FrameStreamConfig& c, LatestFrame& f)
      : config(c),
        frames(f),
        jpeg(f, ImageFormat::Jpeg, static_cast<int>(c.jpeg_quality)),
        rgba(f, ImageFormat::Rgba, 0) {}

  EncodedFrames& encoder(FramePixelFormat format) {
    return format == FramePixelFormat::Jpeg ? jpeg : rgba;
  }

  // One client on its own strand: the hello, then frames one after the other, each the
  // newest when the previous one was taken; meanwhile commands are read from the bare socket
  // (the stream's write timeout is not theirs).
  class Session : public std::enable_shared_from_this<Session> {
   public:
    Session(Impl& server, tcp::socket socket, bool counted)
        : server_(server),
          stream_(std::move(socket)),
          counted_(counted),
          refusing_(!counted),
          format_(server.config.format) {
      if (counted_) server_.clients.fetch_add(1);
      if (refusing_) server_.refusing.fetch_add(1);
      error_code ec;
      peer_ = stream_.socket().remote_endpoint(ec);
      stream_.socket().set_option(tcp::no_delay(true), ec);
    }
    ~Session() {
      end();
      if (refusing_) server_.refusing.fetch_sub(1);
    }

    void start() {
      asio::dispatch(stream_.get_executor(), [self = shared_from_this()] {
        self->writing_ = true;
        self->message_ = encode_hello(self->format_, kServerText);
        self->stream_.expires_after(kWriteTimeout);
        asio::async_write(self->stream_, asio::buffer(self->message_),
                          [self](error_code ec, std::size_t) {
                            self->writing_ = false;
                            if (ec) return self->end();
                            self->read_command();
                            self->next_frame();
                          });
      });
    }

    // Over the limit: the reason, then the connection closes.
    void refuse() {
      asio::dispatch(stream_.get_executor(), [self = shared_from_this()] {
        self->fail(fmt::format("too many clients (output.frame_stream_max_clients = {})",
                               self->server_.config.max_clients));
      });
    }

   private:
    void read_command() {
      asio::async_read(stream_.socket(), asio::buffer(command_),
                       [self = shared_from_this()](error_code ec, std::size_t) {
                         if (ec) {
                           if (self->open_) {
                             spdlog::info("frame stream {}: client went after {} frames",
                                          self->peer(), self->sent_frames_);
                           }
                           return self->end();
                         }
                         self->on_command();
                       });
    }

    void on_command() {
      std::string error;
      const auto format = decode_command(command_.data(), error);
      if (!format) {
        server_.bad_commands.fetch_add(1);
        spdlog::warn("frame stream {}: {}; closing", peer(), error);
        return fail(error + "; closing");
      }
      if (*format != format_) {
        format_ = *format;
        // A wait for the old format is outstanding: its answer is dropped, and the next frame
        // comes in the new one.
        if (!writing_) {
          ++request_;
          next_frame();
        }
      }
      read_command();
    }

    void next_frame() {
      stream_.expires_never();  // waiting for a frame is not the client's delay
      const std::uint64_t request = ++request_;
      const FramePixelFormat format = format_;
      server_.encoder(format).async_newer(sent_, [self = shared_from_this(), request, format](
                                                     std::shared_ptr<const EncodedFrame> frame) {
        asio::post(self->stream_.get_executor(), [self, request, format, frame = std::move(frame)] {
          self->write_frame(request, format, frame);
        });
      });
    }

    void write_frame(std::uint64_t request, FramePixelFormat format,
                     std::shared_ptr<const EncodedFrame> frame) {
      if (!open_ || request != request_) return;  // gone, or a newer request is outstanding
      if (!frame) {  // this frame failed to encode (logged): wait for the next
        if (const auto latest = server_.frames.latest()) sent_ = latest->number;
        return next_frame();
      }
      StreamFrameHeader header;
      header.number = frame->number;
      header.width = frame->width;
      header.height = frame->height;
      header.format = format;
      header.scans = frame->scans;
      header.oldest_scan_time_s = frame->oldest_scan_time_s;
      header.newest_scan_time_s = frame->newest_scan_time_s;
      header.payload_bytes = frame->bytes.size();
      header.quality_level = static_cast<std::uint8_t>(frame->quality.level);
      header.refining = frame->quality.refining;
      header_ = encode_frame_header(header);
      frame_ = std::move(frame);
      const std::array<asio::const_buffer, 2> buffers = {asio::buffer(header_),
                                                         asio::buffer(frame_->bytes)};
      writing_ = true;
      stream_.expires_after(kWriteTimeout);
      asio::async_write(
          stream_, buffers, [self = shared_from_this()](error_code ec, std::size_t bytes) {
            self->writing_ = false;
            if (ec) {
              if (self->open_) {
                spdlog::info(
                    "frame stream {}: ended after {} frames ({})", self->peer(), self->sent_frames_,
                    ec == beast::error::timeout ? "the client stopped reading" : ec.message());
              }
              return self->end();
            }
            ++self->sent_frames_;
            self->server_.frames_sent.fetch_add(1);
            self->server_.bytes_sent.fetch_add(bytes);
            self->sent_ = self->frame_->number;
            self->frame_.reset();
            if (!self->error_.empty()) return self->send_error();
            self->next_frame();
          });
    }

    // Says why and closes: after the frame being written, if one is.
    void fail(std::string text) {
      error_ = std::move(text);
      if (!writing_) send_error();
    }

    void send_error() {
      ++request_;  // no more frames
      uncount();   // closing: room for another client already
      writing_ = true;
      message_ = encode_error(error_);
      stream_.expires_after(kWriteTimeout);
      asio::async_write(stream_, asio::buffer(message_),
                        [self = shared_from_this()](error_code ec, std::size_t) {
                          self->writing_ = false;
                          if (ec) return self->end();
                          // No more sending; what the client still sends is read and dropped until
                          // it closes, so that unread bytes do not make the kernel reset the
                          // connection before it read why.
                          error_code ignored;
                          self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                          self->drain();
                        });
    }

    void drain() {
      stream_.expires_after(kDrainTimeout);
      stream_.async_read_some(asio::buffer(discard_),
                              [self = shared_from_this()](error_code ec, std::size_t) {
                                if (!ec) return self->drain();
                                self->end();
                              });
    }

    // The connection is done: it no longer counts and the socket closes (operations in
    // flight end with operation_aborted); the session ends with the last handler holding it.
    void end() {
      if (!open_) return;
      open_ = false;
      error_code ignored;
      stream_.socket().close(ignored);
      uncount();
    }

    void uncount() {
      if (counted_) {
        counted_ = false;
        server_.clients.fetch_sub(1);
      }
    }

    std::string peer() const {
      return fmt::format("{}:{}", peer_.address().to_string(), peer_.port());
    }

    Impl& server_;
    beast::tcp_stream stream_;
    tcp::endpoint peer_;
    bool counted_;
    const bool refusing_;  // over the limit: an error, then the close
    bool open_ = true;
    FramePixelFormat format_;
    bool writing_ = false;
    std::uint64_t request_ = 0;  // the frame request whose answer is awaited
    std::uint64_t sent_ = 0;     // the newest frame number sent
    std::uint64_t sent_frames_ = 0;
    std::array<std::uint8_t, kCommandBytes> command_{};
    std::array<std::uint8_t, kFrameHeaderBytes> header_{};
    std::shared_ptr<const EncodedFrame> frame_;  // alive while written
    std::string message_;                        // the hello or the error, while written
    std::string error_;                          // set: send it and close
    std::array<char, 512> discard_{};
  };

  void accept() {
    io::accept_connections(
        {acceptor, accept_failures, accept_pause}, [this] { return asio::make_strand(context); },
        [this](tcp::socket socket) { admit(std::move(socket)); }, [](const error_code&) {});
  }

  // A connection accepted: a session, or refused over max_clients.
  void admit(tcp::socket socket) {
    if (clients.load() >= config.max_clients) {
      refused_clients.fetch_add(1);
      // A refusal says why and then drains the client's bytes for a while; a flood of
      // refusals beyond max_clients of them is closed at once, holding no descriptor.
      if (refusing.load() >= config.max_clients) {
        error_code ignored;
        socket.close(ignored);
      } else {
        std::make_shared<Session>(*this, std::move(socket), false)->refuse();
      }
    } else {
      std::make_shared<Session>(*this, std::move(socket), true)->start();
    }
  }
};

FrameStreamServer::FrameStreamServer(const FrameStreamConfig& config, LatestFrame& frames)
    : impl_(std::make_unique<Impl>(config, frames)) {
  Impl& d = *impl_;
  error_code ec;
  const auto ip = asio::ip::make_address(config.address, ec);
  if (ec) {
    throw std::runtime_error(fmt::format("output.frame_stream: \"{}\" is not an IP address ({})",
                                         config.address, ec.message()));
  }
  const tcp::endpoint endpoint(ip, config.port);
  if (ec = io::listen_on(d.acceptor, endpoint); ec) {
    throw std::runtime_error(fmt::format("output.frame_stream: cannot listen on {}:{}: {}",
                                         config.address, config.port, ec.message()));
  }
  d.port = d.acceptor.local_endpoint().port();
  d.accept();
  d.thread = std::thread([&d] { d.context.run(); });
}

FrameStreamServer::~FrameStreamServer() { stop(); }

void FrameStreamServer::stop() {
  Impl& d = *impl_;
  if (!d.thread.joinable()) return;
  asio::post(d.acceptor.get_executor(), [&d] {
    error_code ignored;
    d.acceptor.close(ignored);
    d.accept_pause.cancel();
  });
  d.context.stop();
  d.thread.join();
  d.jpeg.stop();
  d.rgba.stop();
}

std::uint16_t FrameStreamServer::port() const { return impl_->port; }

FrameStreamStatus FrameStreamServer::status() const {
  const Impl& d = *impl_;
  FrameStreamStatus s;
  s.address = d.config.address.find(':') == std::string::npos
                  ? fmt::format("{}:{}", d.config.address, d.port)
                  : fmt::format("[{}]:{}", d.config.address, d.port);
  s.clients = d.clients.load();
  s.refused_clients = d.refused_clients.load();
  s.bad_commands = d.bad_commands.load();
  s.frames_sent = d.frames_sent.load();
  s.bytes_sent = d.bytes_sent.load();
  s.jpeg_encoded = d.jpeg.encoded();
  s.last_jpeg_ms = d.jpeg.last_encode_ms();
  return s;
}

}  // namespace echoslice::daemon
