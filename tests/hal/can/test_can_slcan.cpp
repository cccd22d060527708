// SLCAN (Lawicel) line format and both roles over stream sockets, a pty (the serial-device path)
// and TCP.
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <thread>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/hal_error.h"

namespace nf::hal::can {
namespace {

struct can_frame frame(canid_t id, std::initializer_list<std::uint8_t> data) {
  struct can_frame f;
  std::memset(&f, 0, sizeof f);
  f.can_id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data);
  return f;
}

std::string readAll(int fd, std::size_t want) {
  std::string s;
  char buf[256];
  while (s.size() < want) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    s.append(buf, static_cast<std::size_t>(n));
  }
  return s;
}

TEST(SlcanFormat, StandardExtendedAndRemoteFrames) {
  EXPECT_EQ(formatSlcanFrame(frame(0x101, {0xDE, 0xAD, 0xBE, 0xEF})), "t1014DEADBEEF");
  EXPECT_EQ(formatSlcanFrame(frame(0x12345678 | CAN_EFF_FLAG, {0x01})), "T12345678101");
  EXPECT_EQ(formatSlcanFrame(frame(0x7FF | CAN_RTR_FLAG, {0, 0})), "r7FF2");
  EXPECT_EQ(formatSlcanFrame(frame(0x1 | CAN_EFF_FLAG | CAN_RTR_FLAG, {})), "R000000010");
  EXPECT_EQ(formatSlcanFrame(frame(0x000, {})), "t0000");
  EXPECT_THROW(formatSlcanFrame(frame(CAN_ERR_FLAG, {})), HalError);
}

TEST(SlcanParse, RoundTripsAndAcceptsLowercaseAndTimestamps) {
  struct can_frame f;
  std::string err;
  ASSERT_TRUE(parseSlcanFrame("t1014deadbeef", f, err)) << err;
  EXPECT_EQ(f.can_id, 0x101u);
  EXPECT_EQ(f.len, 4);
  EXPECT_EQ(f.data[3], 0xEF);
  ASSERT_TRUE(parseSlcanFrame("t10120102ABCD", f, err)) << err;  // with the adapter's "Z1" timestamp
  EXPECT_EQ(f.len, 2);
  ASSERT_TRUE(parseSlcanFrame("T1FFFFFFF0", f, err)) << err;
  EXPECT_EQ(f.can_id, 0x1FFFFFFFu | CAN_EFF_FLAG);
  ASSERT_TRUE(parseSlcanFrame("r1238", f, err)) << err;
  EXPECT_EQ(f.can_id, 0x123u | CAN_RTR_FLAG);
  EXPECT_EQ(f.len, 8);
}

TEST(SlcanParse, MalformedLinesNameTheFieldAndPosition) {
  struct can_frame f;
  std::string err;
  EXPECT_FALSE(parseSlcanFrame("t1G14DEADBEEF", f, err));
  EXPECT_EQ(err, "bad hex digit 'G' at position 2 (ID)");
  EXPECT_FALSE(parseSlcanFrame("t1019", f, err));
  EXPECT_EQ(err, "bad DLC '9' at position 4 (0-8)");
  EXPECT_FALSE(parseSlcanFrame("t1014DEAD", f, err));
  EXPECT_EQ(err, "expected 8 data characters after the DLC, got 4");
  EXPECT_FALSE(parseSlcanFrame("t1012DEXX", f, err));
  EXPECT_EQ(err, "bad hex digit 'X' at position 7 (data)");
  EXPECT_FALSE(parseSlcanFrame("T2000000000", f, err));
  EXPECT_EQ(err, "extended ID 20000000 exceeds 1FFFFFFF");
  EXPECT_FALSE(parseSlcanFrame("t80", f, err));
  EXPECT_EQ(err, "line of 3 characters is too short for the ID and DLC");
  EXPECT_FALSE(parseSlcanFrame("x", f, err));
  EXPECT_EQ(err, "not a frame: first character 'x' (expected t, T, r or R)");
  EXPECT_FALSE(parseSlcanFrame("", f, err));
}

TEST(Slcan, HostSetsUpAnAdapterAndFramesFlowBothWays) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  SlcanOptions host_opt;
  host_opt.bitrate = 250000;
  SlcanFrameIo host(fds[0], "host", host_opt);  // sends C, S5, O at once
  SlcanOptions adapter_opt;
  adapter_opt.role = SlcanRole::kAdapter;
  SlcanFrameIo adapter(fds[1], "adapter", adapter_opt);
  EXPECT_FALSE(adapter.channelOpen());
  adapter.writeFrame(makeDataFrame(1, -5, 77, 3));  // waits for the host's "O", then transmits
  EXPECT_TRUE(adapter.channelOpen());
  struct can_frame f;
  double t;
  ASSERT_EQ(host.readFrame(f, t, 1.0), IoStatus::kFrame);
  DecodedFrame d;
  ASSERT_EQ(decodeFrame(f, d), DecodeError::kNone);
  EXPECT_EQ(d.raw, -5);
  EXPECT_EQ(d.counter16, 77);
  host.writeFrame(frame(0x321, {1, 2, 3}));
  ASSERT_EQ(adapter.readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(f.can_id, 0x321u);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(host.readFrame(f, t, 0.05), IoStatus::kTimeout);  // "z" transmit ack is not a frame
  EXPECT_EQ(host.badLines() + adapter.badLines(), 0u);
}

TEST(Slcan, AdapterRefusingTheBitrateIsAnErrorNamingTheCommand) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  SlcanFrameIo host(fds[0], "SLCAN /dev/ttyACM0", SlcanOptions{});
  EXPECT_EQ(readAll(fds[1], 7), "C\rS6\rO\r");
  ASSERT_EQ(::write(fds[1], "\r\a", 2), 2);  // C accepted, S6 refused
  struct can_frame f;
  double t;
  try {
    host.readFrame(f, t, 1.0);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kDeviceException);
    EXPECT_STREQ(e.what(), "SLCAN adapter on SLCAN /dev/ttyACM0 refused command 'S6' (BEL)");
  }
  ::close(fds[1]);
}

TEST(Slcan, UnsupportedBitrateIsAConfigError) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  SlcanOptions o;
  o.bitrate = 333333;
  try {
    SlcanFrameIo host(fds[0], "x", o);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kConfig);
    EXPECT_STREQ(
        e.what(),
        "x: SLCAN bitrate 333333: not one of 10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, 1000000");
  }
  ::close(fds[1]);
}

TEST(Slcan, ClosedAdapterRefusesFramesAndGarbageIsCounted) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  SlcanOptions o;
  o.role = SlcanRole::kAdapter;
  SlcanFrameIo adapter(fds[1], "adapter", o);
  const std::string in = "t1230\rt12\r\nO\rtABC\r" + std::string(40, 'q') + "\rt1231AA\r";
  ASSERT_EQ(::write(fds[0], in.data(), in.size()), static_cast<ssize_t>(in.size()));
  struct can_frame f;
  double t;
  ASSERT_EQ(adapter.readFrame(f, t, 1.0), IoStatus::kFrame);  // only the one after "O"
  EXPECT_EQ(f.can_id, 0x123u);
  EXPECT_EQ(f.data[0], 0xAA);
  EXPECT_EQ(adapter.badLines(), 3u);  // "t12", "tABC", the overlong line
  // BEL for the closed-channel frame and the two bad frame lines, '\r' for O, nothing for the
  // overlong line (dropped up to its terminator), z for the frame.
  EXPECT_EQ(readAll(fds[0], 6), "\a\a\r\az\r");
  ::close(fds[0]);
}

TEST(Slcan, MalformedLinesShowInTheImuIntegrityCounters) {
  // An adapter sends two complete samples with malformed lines between their frames: the samples
  // arrive, and every dropped line is counted where a trial stores its integrity (bad_lines).
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  SlcanFrameIo host(fds[0], "host", SlcanOptions{});
  CanImuSource source(host, 100.0);
  EXPECT_EQ(readAll(fds[1], 7), "C\rS6\rO\r");
  std::string in = "\r\r\r";  // the adapter accepts C, S6, O
  int bad = 0;
  for (std::uint16_t counter = 0; counter < 2; ++counter) {
    for (unsigned i = 0; i < 6; ++i) {
      in += formatSlcanFrame(
                makeDataFrame(i, 1000 + static_cast<std::int32_t>(i), counter, static_cast<std::uint8_t>(counter))) +
            "\r";
      in += i % 2 == 0 ? "t10G8\r" : std::string(40, '7') + "\r";  // a bad hex digit; an overlong line
      ++bad;
    }
  }
  ASSERT_EQ(::write(fds[1], in.data(), in.size()), static_cast<ssize_t>(in.size()));
  ::shutdown(fds[1], SHUT_WR);
  est::ImuSample sample;
  int samples = 0;
  while (source.read(sample, 1.0) == ReadStatus::kSample) ++samples;
  EXPECT_EQ(samples, 2);
  const ImuIntegrity i = source.integrity();
  EXPECT_EQ(i.bad_lines, static_cast<std::uint64_t>(bad));
  EXPECT_EQ(i.bad_lines, host.badLines());
  EXPECT_EQ(i.crc_errors, 0u);
  ::close(fds[1]);
}

TEST(Slcan, SerialDevicePathOverAPty) {
  int master, slave;
  char name[128];
  ASSERT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);
  auto host = openSlcan(name);
  EXPECT_EQ(host->describe(), std::string("SLCAN ") + name);
  EXPECT_EQ(readAll(master, 7), "C\rS6\rO\r");
  const std::string line = "\r\r\rt1078" + std::string("0102030405060708") + "\r";
  ASSERT_EQ(::write(master, line.data(), line.size()), static_cast<ssize_t>(line.size()));
  struct can_frame f;
  double t;
  ASSERT_EQ(host->readFrame(f, t, 1.0), IoStatus::kFrame);
  EXPECT_EQ(f.can_id, kIdStatus);
  EXPECT_EQ(f.data[7], 8);
  host.reset();
  ::close(slave);
  ::close(master);
}

TEST(Slcan, TcpUrlConnectsToAListeningAdapter) {
  TcpListener listener;
  std::thread adapter_thread([&] {
    const int fd = listener.accept(5.0);
    ASSERT_GE(fd, 0);
    SlcanOptions o;
    o.role = SlcanRole::kAdapter;
    SlcanFrameIo adapter(fd, "adapter", o);
    adapter.writeFrame(frame(0x105, {9}));
    struct can_frame f;
    double t;
    EXPECT_EQ(adapter.readFrame(f, t, 5.0), IoStatus::kFrame);
    EXPECT_EQ(f.can_id, 0x106u);
  });
  auto host = openSlcan("tcp://127.0.0.1:" + std::to_string(listener.port()));
  struct can_frame f;
  double t;
  ASSERT_EQ(host->readFrame(f, t, 5.0), IoStatus::kFrame);
  EXPECT_EQ(f.can_id, 0x105u);
  host->writeFrame(frame(0x106, {}));
  adapter_thread.join();
}

TEST(Slcan, BadUrlsAreRejectedWithTheUrl) {
  try {
    openSlcan("tcp://localhost");
    FAIL();
  } catch (const HalError& e) {
    EXPECT_STREQ(e.what(), "SLCAN port 'tcp://localhost' (expected tcp://HOST:PORT): missing :PORT");
  }
  try {
    openSlcan("/nonexistent/ttyUSB9");
    FAIL();
  } catch (const HalError& e) {
    EXPECT_STREQ(e.what(), "open SLCAN device /nonexistent/ttyUSB9: No such file or directory");
  }
}

}  // namespace
}  // namespace nf::hal::can
