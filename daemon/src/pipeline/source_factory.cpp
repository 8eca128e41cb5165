#include "source_factory.hpp"

#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "echoslice/io/sources/igtl_client.hpp"
#include "echoslice/io/sources/replay_source.hpp"
#include "echoslice/io/sources/synthetic_source.hpp"
#include "echoslice/io/sources/tcp_scan_client.hpp"
#include "echoslice/io/sources/tcp_scan_server.hpp"
#include "echoslice/io/sources/udp_scan_receiver.hpp"
#include "echoslice/io/sources/usb_scan_source.hpp"
#include "echoslice/io/sources/watched_directory_source.hpp"

namespace echoslice::daemon {

namespace {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace

std::unique_ptr<io::ScanSource> make_source(const SourceConfig& source, const DaemonConfig& config,
                                            io::ScanQueue& queue, const RejectionReport& report) {
  try {
    return std::visit(
        Overloaded{
            [&](const TcpListenSource& tcp) -> std::unique_ptr<io::ScanSource> {
              const std::string name = fmt::format("tcp {}:{}", tcp.address, tcp.port);
              io::TcpServerOptions options = tcp.options;
              options.log = [](const std::string& line) { spdlog::warn("{}", line); };
              return std::make_unique<io::TcpScanServer>(
                  tcp.address, tcp.port, queue, config.decoder,
                  [report, name](const io::Rejected& r) { report(name, r); }, options);
            },
            [&](const TcpConnectSource& tcp) -> std::unique_ptr<io::ScanSource> {
              const std::string name = fmt::format("tcp {}:{}", tcp.options.host, tcp.options.port);
              io::TcpClientOptions options = tcp.options;
              options.limits = config.decoder;
              return std::make_unique<io::TcpScanClient>(
                  options, queue, [report, name](const io::Rejected& r) { report(name, r); });
            },
            [&](const UdpListenSource& udp) -> std::unique_ptr<io::ScanSource> {
              const std::string name = fmt::format("udp {}:{}", udp.address, udp.port);
              return std::make_unique<io::UdpScanReceiver>(
                  udp.address, udp.port, queue, config.decoder,
                  [report, name](const io::Rejected& r) { report(name, r); }, udp.options);
            },
            [&](const UsbSourceConfig& usb) -> std::unique_ptr<io::ScanSource> {
              const std::string name = fmt::format("usb {}", io::to_string(usb.options.device));
              return std::make_unique<io::UsbScanSource>(
                  usb.options, queue, config.decoder,
                  [report, name](const io::Rejected& r) { report(name, r); });
            },
            [&](const IgtlSourceConfig& igtl) -> std::unique_ptr<io::ScanSource> {
              io::IgtlClientOptions options = igtl.options;
              options.limits = config.render.limits;
              const std::string name = fmt::format("igtl {}:{}", options.host, options.port);
              return std::make_unique<io::IgtlScanClient>(
                  options, queue, [report, name](const io::Rejected& r) { report(name, r); });
            },
            [&](const SyntheticSourceConfig& synthetic) -> std::unique_ptr<io::ScanSource> {
              return std::make_unique<io::SyntheticSource>(synthetic.options, queue);
            },
            [&](const ReplaySourceConfig& replay) -> std::unique_ptr<io::ScanSource> {
              const std::string name = fmt::format("replay {}", replay.path.string());
              io::ReplayOptions options = replay.options;
              options.recording.limits = config.render.limits;  // [scan] holds for every source
              return std::make_unique<io::ReplaySource>(
                  replay.path, queue, options,
                  [report, name](const io::Rejected& r) { report(name, r); });
            },
            [&](const WatchSourceConfig& watch) -> std::unique_ptr<io::ScanSource> {
              const std::string name = fmt::format("watch {}", watch.directory.string());
              io::WatchedDirectoryOptions options = watch.options;
              options.limits = config.render.limits;
              return std::make_unique<io::WatchedDirectorySource>(
                  watch.directory, queue, options,
                  [report, name](const io::Rejected& r) { report(name, r); });
            },
        },
        source.settings);
  } catch (const std::exception& error) {  // runtime_error, and invalid_argument for options
    throw std::runtime_error(fmt::format("source at {}: {}", source.origin, error.what()));
  }
}

}  // namespace echoslice::daemon
