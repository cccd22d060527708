// Helper for the peer tests (peer_*.py): drives our CAN stack from the command line so programs
// we did not write (python-can, can-utils) can check its output and feed it input.
//   can_peer_tool write-log PATH SAMPLES        simulated IMU -> candump log; prints each frame
//   can_peer_tool decode-log PATH RATE          candump log -> CanImuSource; prints raw samples
//   can_peer_tool slcan-serve host|adapter SAMPLES ECHO
//                                               listen on 127.0.0.1:0 (prints "PORT p"), speak
//                                               SLCAN in that role: send SAMPLES simulated samples,
//                                               then print the ECHO frames received
//   can_peer_tool socketcan IFACE SAMPLES       SimImu and CanImuSource on a real CAN interface
// Frames print as "ID DATAHEX" (ID 3 hex digits); exit 0 on success, 1 with a reason on stderr.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/hal_error.h"

namespace {

using namespace nf::hal::can;

std::string show(const struct can_frame& f) {
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "%03X ", f.can_id & CAN_SFF_MASK);
  for (unsigned i = 0; i < f.len && i < 8; ++i)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "%02X", f.data[i]);
  return buf;
}

/// Prints every frame written, then passes it on.
class PrintingIo : public FrameIo {
 public:
  PrintingIo(FrameIo& inner, const char* prefix) : inner_(inner), prefix_(prefix) {}
  IoStatus readFrame(struct can_frame& f, double& t, double timeout) override {
    return inner_.readFrame(f, t, timeout);
  }
  void writeFrame(const struct can_frame& f) override {
    inner_.writeFrame(f);
    std::cout << prefix_ << show(f) << '\n';
  }
  void interrupt() override { inner_.interrupt(); }
  std::string describe() const override { return inner_.describe(); }

 private:
  FrameIo& inner_;
  const char* prefix_;
};

/// Deterministic, sign-varied increments (negative values exercise the two's complement).
SimImu::SampleFn pattern() {
  auto k = std::make_shared<std::uint64_t>(0);
  return [k] {
    nf::est::ImuSample s;
    s.seq = (*k)++;
    s.dt = 0.01;
    s.t = static_cast<double>(s.seq + 1) * 0.01;
    const double x = static_cast<double>(s.seq);
    s.dtheta = Eigen::Vector3d(1e-5 * std::sin(x), -2e-5 * std::cos(x), 1.7e-3);
    s.dv = Eigen::Vector3d(1e-3 * std::sin(0.1 * x), 0.0, -0.0980665);
    return s;
  };
}

int writeLog(const std::string& path, std::uint64_t samples) {
  CandumpSinkIo sink(path);
  PrintingIo out(sink, "");
  SimImuConfig cfg;
  cfg.max_samples = samples;
  auto gen = pattern();
  SimImu imu(
      out,
      [&] {
        auto s = gen();
        sink.setFrameTime(1700000000.0 + s.t);
        return s;
      },
      cfg);
  imu.run();
  sink.writer().flush();
  return 0;
}

int decodeLog(const std::string& path, double rate) {
  CanImuSource source(std::make_unique<CandumpReplayIo>(path), rate);
  nf::est::ImuSample s;
  while (source.read(s, 0.0) == nf::hal::ReadStatus::kSample) {
    std::cout << s.seq;
    for (int i = 0; i < 3; ++i) std::cout << ' ' << std::llround(s.dtheta[i] / kDthetaLsb);
    for (int i = 0; i < 3; ++i) std::cout << ' ' << std::llround(s.dv[i] / kDvLsb);
    std::cout << '\n';
  }
  const auto i = source.integrity();
  std::cout << "integrity frames=" << i.frames << " samples=" << i.samples << " dropped=" << i.dropped_samples
            << " incomplete=" << i.incomplete_samples << " crc=" << i.crc_errors << " dlc=" << i.bad_dlc
            << " rolling=" << i.rolling_counter_errors << " dup=" << i.duplicated_samples
            << " ooo=" << i.out_of_order_samples << '\n';
  if (auto st = source.lastStatus()) {
    std::cout << "status counter=" << st->sample_counter << " temperature=" << st->temperature_c
              << " flags=" << st->bit_flags << '\n';
  }
  return 0;
}

int slcanServe(const std::string& role, std::uint64_t samples, int echo) {
  TcpListener listener;
  std::cout << "PORT " << listener.port() << std::endl;
  const int fd = listener.accept(30.0);
  if (fd < 0) throw nf::hal::HalError(nf::hal::HalErrorKind::kTimeout, "no SLCAN client connected within 30 s");
  SlcanOptions o;
  o.role = role == "adapter" ? SlcanRole::kAdapter : SlcanRole::kHost;
  if (o.role == SlcanRole::kHost) {
    // pyserial's socket:// handler discards whatever arrived before its open() finished, so a
    // host that transmits at once loses frames. Wait for python-can's own setup commands (sent
    // after that reset); the adapter role waits for "O" by itself.
    struct pollfd p {
      fd, POLLIN, 0
    };
    ::poll(&p, 1, 30000);
  }
  SlcanFrameIo io(fd, "SLCAN peer", o);
  PrintingIo out(io, "SENT ");
  SimImuConfig cfg;
  cfg.max_samples = samples;
  cfg.end_stream_when_done = false;
  SimImu imu(out, pattern(), cfg);
  imu.run();
  std::cout << std::flush;
  for (int n = 0; n < echo;) {
    struct can_frame f;
    double t;
    const IoStatus st = io.readFrame(f, t, 30.0);
    if (st != IoStatus::kFrame)
      throw nf::hal::HalError(nf::hal::HalErrorKind::kTimeout, "peer sent only " + std::to_string(n) + " frames");
    std::cout << "RECV " << show(f) << '\n';
    ++n;
  }
  std::cout << "badlines " << io.badLines() << std::endl;
  return 0;
}

int socketcan(const std::string& iface, std::uint64_t samples) {
  auto tx = openSocketCan(iface);
  auto rx = openSocketCan(iface);
  SimImuConfig cfg;
  cfg.max_samples = samples;
  cfg.end_stream_when_done = false;  // a CAN bus never ends: the reader stops at the count
  SimImu imu(*tx, pattern(), cfg);
  CanImuSource source(*rx, 100.0);
  imu.start();
  nf::est::ImuSample s;
  std::uint64_t n = 0;
  while (n < samples && source.read(s, 5.0) == nf::hal::ReadStatus::kSample) {
    if (s.seq != n)
      throw nf::hal::HalError(nf::hal::HalErrorKind::kProtocol,
                              "sample " + std::to_string(n) + " arrived as " + std::to_string(s.seq));
    ++n;
  }
  imu.join();
  const auto i = source.integrity();
  std::cout << "samples " << n << " dropped " << i.dropped_samples << " crc " << i.crc_errors << '\n';
  return n == samples && i.dropped_samples == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "write-log" && argc == 4) return writeLog(argv[2], std::stoull(argv[3]));
    if (cmd == "decode-log" && argc == 4) return decodeLog(argv[2], std::stod(argv[3]));
    if (cmd == "slcan-serve" && argc == 5) return slcanServe(argv[2], std::stoull(argv[3]), std::stoi(argv[4]));
    if (cmd == "socketcan" && argc == 4) return socketcan(argv[2], std::stoull(argv[3]));
    std::cerr << "usage: can_peer_tool write-log PATH N | decode-log PATH RATE | slcan-serve host|adapter N ECHO | "
                 "socketcan IFACE N\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "can_peer_tool: " << e.what() << '\n';
    return 1;
  }
}
