#include "source_factory.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "echoslice/io/synthetic_source.hpp"
#include "echoslice/io/tcp_scan_server.hpp"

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
              return std::make_unique<io::TcpScanServer>(
                  tcp.address, tcp.port, queue, config.decoder,
                  [report, name](const io::Rejected& r) { report(name, r); });
            },
            [&](const SyntheticSourceConfig& synthetic) -> std::unique_ptr<io::ScanSource> {
              return std::make_unique<io::SyntheticSource>(synthetic.options, queue);
            },
        },
        source.settings);
  } catch (const std::runtime_error& error) {
    throw std::runtime_error(fmt::format("source at {}: {}", source.origin, error.what()));
  }
}

}  // namespace echoslice::daemon
