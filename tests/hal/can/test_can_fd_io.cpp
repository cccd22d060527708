// FdFrameIo over real socketpairs and pipes, with the SocketApi seam injecting the failures a
// SocketCAN socket can produce (EAGAIN, EINTR, short records, EOF, ENOBUFS, EPIPE), and the
// SocketCAN opener's error paths.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <functional>
#include <thread>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/hal_error.h"

namespace nf::hal::can {
namespace {

/// Passes through to the OS unless a scripted fault is queued for the call.
class ScriptedApi : public SocketApi {
 public:
  struct Fault {
    int err = 0;             // errno to fail with (0: none)
    ssize_t short_len = -1;  // >= 0: transfer only this many bytes
    bool eof = false;
  };
  std::deque<Fault> read_faults, write_faults;
  std::function<int(int, int, int)> on_socket;
  std::function<int(int, unsigned long, void*)> on_ioctl;
  std::vector<std::pair<int, int>> setsockopts;  // (level, name)
  struct can_filter filter {};
  bool bound = false;
  int recv_calls = 0;

  int socket(int d, int t, int p) override { return on_socket ? on_socket(d, t, p) : SocketApi::socket(d, t, p); }
  int ioctl(int fd, unsigned long r, void* a) override {
    return on_ioctl ? on_ioctl(fd, r, a) : SocketApi::ioctl(fd, r, a);
  }
  int setsockopt(int fd, int level, int name, const void* v, socklen_t len) override {
    setsockopts.emplace_back(level, name);
    if (level == SOL_CAN_RAW && name == CAN_RAW_FILTER) std::memcpy(&filter, v, sizeof filter);
    if (level == SOL_CAN_RAW) return 0;  // the fake CAN socket is a socketpair: pretend
    return SocketApi::setsockopt(fd, level, name, v, len);
  }
  int bind(int, const struct sockaddr* a, socklen_t) override {
    bound = reinterpret_cast<const struct sockaddr_can*>(a)->can_family == AF_CAN;
    return 0;
  }
  ssize_t recvmsg(int fd, struct msghdr* m, int flags) override {
    ++recv_calls;
    if (!read_faults.empty()) {
      const Fault f = read_faults.front();
      read_faults.pop_front();
      if (f.err) {
        errno = f.err;
        return -1;
      }
      if (f.eof) return 0;
      if (f.short_len >= 0) {
        const ssize_t n = SocketApi::recvmsg(fd, m, flags);  // consume the whole record...
        return n < 0 ? n : std::min(n, f.short_len);         // ...but report it short
      }
    }
    return SocketApi::recvmsg(fd, m, flags);
  }
  ssize_t read(int fd, void* buf, std::size_t count) override {
    if (!read_faults.empty()) {
      const Fault f = read_faults.front();
      read_faults.pop_front();
      if (f.err) {
        errno = f.err;
        return -1;
      }
      if (f.short_len >= 0) count = static_cast<std::size_t>(f.short_len);
    }
    return SocketApi::read(fd, buf, count);
  }
  ssize_t send(int fd, const void* buf, std::size_t count, int flags) override {
    if (!write_faults.empty()) {
      const Fault f = write_faults.front();
      write_faults.pop_front();
      if (f.err) {
        errno = f.err;
        return -1;
      }
    }
    return SocketApi::send(fd, buf, count, flags);
  }
  ssize_t write(int fd, const void* buf, std::size_t count) override {
    if (!write_faults.empty()) {
      const Fault f = write_faults.front();
      write_faults.pop_front();
      if (f.err) {
        errno = f.err;
        return -1;
      }
      if (f.short_len >= 0) count = static_cast<std::size_t>(f.short_len);
    }
    return SocketApi::write(fd, buf, count);
  }
};

struct Pair {
  int a = -1, b = -1;
  explicit Pair(int type = SOCK_SEQPACKET) {
    int fds[2];
    if (socketpair(AF_UNIX, type, 0, fds) != 0) throw std::runtime_error("socketpair");
    a = fds[0];
    b = fds[1];
  }
};

struct can_frame frameN(int n) {
  return makeDataFrame(static_cast<unsigned>(n % 6), n * 1000, static_cast<std::uint16_t>(n), 0);
}

TEST(FdFrameIo, SocketpairCarriesRecordsWithKernelTimestamps) {
  Pair p;
  FdFrameIo tx(p.a, "tx"), rx(p.b, "rx");
  const double before = wallTimeNow();
  for (int i = 0; i < 5; ++i) tx.writeFrame(frameN(i));
  for (int i = 0; i < 5; ++i) {
    struct can_frame f;
    double t = 0;
    ASSERT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
    EXPECT_EQ(std::memcmp(&f, &(const struct can_frame&)frameN(i), sizeof f), 0);
    EXPECT_GE(t, before - 1e-3);  // SO_TIMESTAMP (microseconds) of this wall clock
    EXPECT_LE(t, wallTimeNow() + 1e-3);
  }
  struct can_frame f;
  double t;
  EXPECT_EQ(rx.readFrame(f, t, 0.0), IoStatus::kTimeout);
}

TEST(FdFrameIo, EagainAndEintrAreRetriedTransparently) {
  Pair p;
  ScriptedApi api;
  api.read_faults = {{EAGAIN}, {EINTR}, {EAGAIN}};
  FdFrameIo tx(p.a, "tx"), rx(p.b, "rx", api);
  tx.writeFrame(frameN(3));
  struct can_frame f;
  double t;
  ASSERT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(f.can_id, frameN(3).can_id);
  EXPECT_EQ(api.recv_calls, 4);
}

TEST(FdFrameIo, ShortRecordOnASeqpacketSocketIsDiscardedAndCounted) {
  Pair p;
  ScriptedApi api;
  api.read_faults = {{0, 7}};
  FdFrameIo tx(p.a, "tx"), rx(p.b, "rx", api);
  tx.writeFrame(frameN(1));
  tx.writeFrame(frameN(2));
  struct can_frame f;
  double t;
  ASSERT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(f.can_id, frameN(2).can_id);  // the short one is gone, the next is intact
  EXPECT_EQ(rx.badRecords(), 1u);
}

TEST(FdFrameIo, ShortReadsOnAStreamAreReassembled) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  ScriptedApi api;
  api.read_faults = {{0, 5}, {EAGAIN}, {0, 3}, {0, 1}};
  FdFrameIo rx(fds[0], "pipe", api);
  FdFrameIo tx(fds[1], "pipe-w");
  tx.writeFrame(frameN(4));
  tx.writeFrame(frameN(5));
  struct can_frame f;
  double t;
  ASSERT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(std::memcmp(&f, &(const struct can_frame&)frameN(4), sizeof f), 0);
  ASSERT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(std::memcmp(&f, &(const struct can_frame&)frameN(5), sizeof f), 0);
}

TEST(FdFrameIo, ShortWritesOnAStreamAreCompleted) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  ScriptedApi api;
  api.write_faults = {{0, 3}, {EAGAIN}, {EINTR}, {0, 6}};
  FdFrameIo tx(fds[1], "pipe-w", api);
  FdFrameIo rx(fds[0], "pipe");
  tx.writeFrame(frameN(7));
  struct can_frame f;
  double t;
  ASSERT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(std::memcmp(&f, &(const struct can_frame&)frameN(7), sizeof f), 0);
}

TEST(FdFrameIo, PeerCloseIsEndOfStreamAfterTheQueuedFrames) {
  Pair p;
  FdFrameIo rx(p.b, "rx");
  {
    FdFrameIo tx(p.a, "tx");
    tx.writeFrame(frameN(1));
  }
  struct can_frame f;
  double t;
  EXPECT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kEndOfStream);
}

TEST(FdFrameIo, InjectedEofEndsTheStream) {
  Pair p;
  ScriptedApi api;
  api.read_faults = {{0, -1, true}};
  FdFrameIo tx(p.a, "tx"), rx(p.b, "rx", api);
  tx.writeFrame(frameN(1));
  struct can_frame f;
  double t;
  EXPECT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kEndOfStream);
}

TEST(FdFrameIo, EofInsideARecordOnAStreamIsAProtocolError) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  FdFrameIo rx(fds[0], "pipe");
  ASSERT_EQ(write(fds[1], "abcde", 5), 5);
  close(fds[1]);
  struct can_frame f;
  double t;
  try {
    rx.readFrame(f, t, 1.0);
    FAIL() << "no error";
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kProtocol);
    EXPECT_STREQ(e.what(), "pipe: end of stream inside a CAN record (5 of 16 bytes)");
  }
}

TEST(FdFrameIo, WriteToAClosedPeerIsAConnectionErrorNotSigpipe) {
  Pair p;
  FdFrameIo tx(p.a, "imu link");
  close(p.b);
  try {
    tx.writeFrame(frameN(1));
    FAIL() << "no error";
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kConnection);
    EXPECT_NE(std::string(e.what()).find("write to imu link: peer closed"), std::string::npos) << e.what();
  }
}

TEST(FdFrameIo, EnobufsFromAFullCanQueueIsRetried) {
  Pair p;
  ScriptedApi api;
  api.write_faults = {{ENOBUFS}, {ENOBUFS}};
  FdFrameIo tx(p.a, "tx", api), rx(p.b, "rx");
  tx.writeFrame(frameN(2));
  struct can_frame f;
  double t;
  EXPECT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame);
}

TEST(FdFrameIo, OtherErrorsNameTheCall) {
  Pair p;
  ScriptedApi api;
  api.read_faults = {{ENETDOWN}};
  FdFrameIo tx(p.a, "tx"), rx(p.b, "SocketCAN can0", api);
  tx.writeFrame(frameN(2));
  struct can_frame f;
  double t;
  try {
    rx.readFrame(f, t, 1.0);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kSystem);
    EXPECT_STREQ(e.what(), "recvmsg on SocketCAN can0: Network is down");
  }
}

TEST(FdFrameIo, InterruptWakesABlockedReaderAndWriter) {
  Pair p;
  FdFrameIo rx(p.b, "rx");
  std::thread t([&] {
    struct can_frame f;
    double ts;
    EXPECT_EQ(rx.readFrame(f, ts, -1.0), IoStatus::kEndOfStream);
  });
  rx.interrupt();
  t.join();
  FdFrameIo tx(p.a, "tx");
  tx.interrupt();
  EXPECT_THROW(tx.writeFrame(frameN(1)), HalError);
}

TEST(FdFrameIo, BatchedWritesKeepRecordsAndOrder) {
  for (const int type : {SOCK_SEQPACKET, SOCK_STREAM}) {
    Pair p(type);
    FdFrameIo tx(p.a, "tx"), rx(p.b, "rx");
    std::vector<struct can_frame> frames;
    for (int i = 0; i < 10; ++i) frames.push_back(frameN(i));  // within the seqpacket queue (10)
    tx.writeFrames(frames.data(), frames.size());
    for (int i = 0; i < 10; ++i) {
      struct can_frame f;
      double t;
      ASSERT_EQ(rx.readFrame(f, t, 1.0), IoStatus::kFrame) << type;
      EXPECT_EQ(std::memcmp(&f, &frames[static_cast<std::size_t>(i)], sizeof f), 0) << type << " frame " << i;
    }
    EXPECT_EQ(rx.badRecords(), 0u);
  }
}

TEST(FdFrameIo, BatchedWriteToAClosedPeerIsAConnectionError) {
  Pair p;
  FdFrameIo tx(p.a, "imu link");
  close(p.b);
  const struct can_frame frames[2] = {frameN(1), frameN(2)};
  EXPECT_THROW(tx.writeFrames(frames, 2), HalError);
}

TEST(SocketCan, NoKernelCanGivesAClearError) {
  ScriptedApi api;
  api.on_socket = [](int, int, int) {
    errno = EAFNOSUPPORT;
    return -1;
  };
  try {
    openSocketCan("can0", api);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kSystem);
    EXPECT_STREQ(e.what(),
                 "socket(PF_CAN, SOCK_RAW, CAN_RAW) for CAN interface 'can0': Address family not supported by protocol "
                 "(this kernel has no CAN support; use an SLCAN adapter or replay a candump log)");
  }
}

TEST(SocketCan, ThisMachinesKernelEitherOpensOrSaysWhy) {
  try {
    openSocketCan("nfbench-nocan");
    FAIL() << "an interface of that name should not exist";
  } catch (const HalError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("no CAN support") != std::string::npos ||
                what.find("ioctl(SIOCGIFINDEX)") != std::string::npos)
        << what;
  }
}

TEST(SocketCan, UnknownInterfaceNamesTheIoctl) {
  ScriptedApi api;
  api.on_socket = [](int, int, int) { return ::socket(AF_UNIX, SOCK_SEQPACKET, 0); };
  api.on_ioctl = [](int, unsigned long, void*) {
    errno = ENODEV;
    return -1;
  };
  try {
    openSocketCan("can7", api);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_STREQ(e.what(), "ioctl(SIOCGIFINDEX) on CAN interface 'can7': No such device");
  }
  EXPECT_THROW(openSocketCan("a-name-longer-than-15", api), HalError);
}

TEST(SocketCan, OpenerSetsOurFilterErrorFramesAndTimestampsThenBinds) {
  Pair p;
  ScriptedApi api;
  const int fake = p.a;
  api.on_socket = [fake](int d, int t, int pr) {
    EXPECT_EQ(d, PF_CAN);
    EXPECT_EQ(t, SOCK_RAW);
    EXPECT_EQ(pr, CAN_RAW);
    return fake;
  };
  api.on_ioctl = [](int, unsigned long, void* arg) {
    static_cast<struct ifreq*>(arg)->ifr_ifindex = 3;
    return 0;
  };
  auto io = openSocketCan("vcan0", api);
  EXPECT_TRUE(api.bound);
  EXPECT_EQ(api.filter.can_id, kFilterId);
  EXPECT_EQ(api.filter.can_mask, kFilterMask | CAN_EFF_FLAG | CAN_RTR_FLAG);
  // The filter passes exactly our seven IDs of the 0x100 block and nothing else standard.
  for (std::uint32_t id = 0; id <= CAN_SFF_MASK; ++id) {
    const bool pass = (id & api.filter.can_mask) == (api.filter.can_id & api.filter.can_mask);
    EXPECT_EQ(pass, id >= 0x100 && id <= 0x107) << std::hex << id;
  }
  const auto has = [&](int level, int name) {
    return std::find(api.setsockopts.begin(), api.setsockopts.end(), std::make_pair(level, name)) !=
           api.setsockopts.end();
  };
  EXPECT_TRUE(has(SOL_CAN_RAW, CAN_RAW_ERR_FILTER));
  EXPECT_TRUE(has(SOL_SOCKET, SO_TIMESTAMP));
  EXPECT_EQ(io->describe(), "SocketCAN vcan0");
  // The same I/O loop then runs over it.
  FdFrameIo peer(p.b, "peer");
  peer.writeFrame(frameN(1));
  struct can_frame f;
  double t;
  EXPECT_EQ(io->readFrame(f, t, 1.0), IoStatus::kFrame);
}

// A bus that never runs dry but carries no sample of ours (a flood of foreign frames): the
// reader takes queued frames without the clock, yet must still time out, and only a bounded
// number of frames after the deadline (it looks at the clock at least every 64 queued frames,
// then counts every frame past the deadline).
class FloodIo : public FrameIo {
 public:
  IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double) override {
    std::memset(&frame, 0, sizeof frame);
    frame.can_id = 0x7ff;
    frame.can_dlc = 8;
    rx_time_s = 0.0;
    ++reads;
    return IoStatus::kFrame;
  }
  void writeFrame(const struct can_frame&) override {}
  std::string describe() const override { return "flood"; }
  long reads = 0;
};

TEST(CanImuSource, AFloodOfForeignFramesStillTimesOutSoonAfterTheDeadline) {
  FloodIo io;
  CanImuSource source(io, 100.0);
  est::ImuSample sample;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(source.read(sample, 0.05), ReadStatus::kTimeout);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(took, 0.05);
  EXPECT_GT(source.integrity().unknown_frames, 0u);
  // From a deadline already passed (timeout 0), at most one clock-free run of 64 queued frames
  // plus 64 frames counted past the deadline are read before the timeout.
  io.reads = 0;
  EXPECT_EQ(source.read(sample, 0.0), ReadStatus::kTimeout);
  EXPECT_LE(io.reads, 64 + 64 + 2);
}

}  // namespace
}  // namespace nf::hal::can
