// candump log lines (can-utils `candump -l` format), the writer, replay and recording.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <random>
#include <thread>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/hal_error.h"

#include <linux/can/error.h>

namespace nf::hal::can {
namespace {

std::string tempPath(const char* stem) {
  return (testing::TempDir() + stem + std::to_string(::getpid()) + ".log");
}

struct can_frame frame(canid_t id, std::initializer_list<std::uint8_t> data) {
  struct can_frame f;
  std::memset(&f, 0, sizeof f);
  f.can_id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data);
  return f;
}

TEST(CandumpLine, FormatsLikeCandumpL) {
  EXPECT_EQ(formatCandumpLine(frame(0x101, {1, 2, 3, 4, 5, 6, 7, 8}), 1700000000.123456, "can0"),
            "(1700000000.123456) can0 101#0102030405060708");
  EXPECT_EQ(formatCandumpLine(frame(0x1ABCDEF0 | CAN_EFF_FLAG, {0xFF}), 12.5, "vcan1"),
            "(0000000012.500000) vcan1 1ABCDEF0#FF");
  EXPECT_EQ(formatCandumpLine(frame(0x123 | CAN_RTR_FLAG, {0, 0, 0}), 1.0, "can0"), "(0000000001.000000) can0 123#R3");
  EXPECT_EQ(formatCandumpLine(frame(0x7FF, {}), 1.0, "can0"), "(0000000001.000000) can0 7FF#");
  EXPECT_EQ(formatCandumpLine(frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}), 1.0, "can0"),
            "(0000000001.000000) can0 20000040#0000000000000000");
  // Microseconds round and carry into the seconds.
  EXPECT_EQ(formatCandumpLine(frame(0x101, {}), 41.9999996, "can0"), "(0000000042.000000) can0 101#");
}

TEST(CandumpLine, ParsesWhatItFormats) {
  const struct can_frame in[] = {frame(0x101, {1, 2, 3, 4, 5, 6, 7, 8}), frame(0x1ABCDEF0 | CAN_EFF_FLAG, {0xFF}),
                                 frame(0x123 | CAN_RTR_FLAG, {0, 0, 0}), frame(0x7FF, {}),
                                 frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0})};
  for (const auto& f : in) {
    const std::string line = formatCandumpLine(f, 1700000000.25, "can0");
    struct can_frame out;
    double t;
    std::string iface, err;
    ASSERT_TRUE(parseCandumpLine(line, out, t, iface, err)) << line << ": " << err;
    EXPECT_EQ(std::memcmp(&out, &f, sizeof f), 0) << line;
    EXPECT_DOUBLE_EQ(t, 1700000000.25);
    EXPECT_EQ(iface, "can0");
  }
}

TEST(CandumpLine, MalformedLinesNameTheField) {
  struct can_frame f;
  double t;
  std::string iface, err;
  const std::pair<const char*, const char*> cases[] = {
      {"1700000000.123456 can0 101#00", "expected '(' at position 0 (timestamp)"},
      {"(1700000000.1234) can0 101#00", "timestamp must be (SECONDS.USEC) with 6 microsecond digits"},
      {"(1700000000.123456) can0 1011#00",
       "ID at position 25 must have 3 (standard) or 8 (extended) hex digits, has 4"},
      {"(1700000000.123456) can0 1G1#00", "bad hex digit 'G' at position 26 (ID)"},
      {"(1700000000.123456) can0 101#0", "odd number of data digits at position 29"},
      {"(1700000000.123456) can0 101#000102030405060708", "more than 8 data bytes at position 45"},
      {"(1700000000.123456) can0 101##1000102", "CAN FD frame ('##') at position 28: only classic CAN is supported"},
      {"(1700000000.123456) can0 101", "missing '#' between ID and data"},
      {"(1700000000.123456) can0 101#0Z", "bad hex digit at position 30 (data)"},
      {"(1700000000.123456) can0 800#", "standard ID exceeds 7FF"},
      {"(1700000000.123456) can0 101#00 X", "unexpected 'X' at position 32 (expected direction R or T)"},
  };
  for (const auto& [line, expected] : cases) {
    EXPECT_FALSE(parseCandumpLine(line, f, t, iface, err)) << line;
    EXPECT_EQ(err, expected) << line;
  }
}

TEST(CandumpLine, AcceptsTheDirectionFlagOfNewerWriters) {
  // python-can's CanutilsLogWriter and candump -L of can-utils >= 2021 append " R" / " T".
  struct can_frame f;
  double t;
  std::string iface, err;
  ASSERT_TRUE(parseCandumpLine("(1700000000.000010) can0 102#FCFFFFFF000000F5 R", f, t, iface, err)) << err;
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[7], 0xF5);
  ASSERT_TRUE(parseCandumpLine("(1700000000.000010) can0 102#01 T\r", f, t, iface, err)) << err;
  EXPECT_EQ(f.len, 1);
}

TEST(Candump, WriterAndReplayRoundTripWithMicrosecondTimes) {
  const std::string path = tempPath("roundtrip");
  std::mt19937_64 rng(3);
  std::vector<std::pair<struct can_frame, double>> sent;
  {
    CandumpWriter w(path, "can0");
    SampleEncoder enc;
    for (std::uint64_t k = 0; k < 500; ++k) {
      est::ImuSample s;
      s.seq = k;
      s.dtheta = Eigen::Vector3d::Random() * 1e-3;
      s.dv = Eigen::Vector3d::Random() * 0.1;
      for (const auto& f : enc.encode(s)) {
        const double t = 1700000000.0 + 1e-6 * static_cast<double>(rng() % 1000000000);
        w.write(f, t);
        sent.emplace_back(f, t);
      }
    }
  }
  CandumpReplayIo replay(path);
  for (const auto& [f, t] : sent) {
    struct can_frame g;
    double tg;
    ASSERT_EQ(replay.readFrame(g, tg, 0.0), IoStatus::kFrame);
    ASSERT_EQ(std::memcmp(&f, &g, sizeof f), 0);
    ASSERT_NEAR(tg, t, 1e-6);
  }
  struct can_frame g;
  double tg;
  EXPECT_EQ(replay.readFrame(g, tg, 0.0), IoStatus::kEndOfStream);
  EXPECT_THROW(replay.writeFrame(g), HalError);
  std::remove(path.c_str());
}

TEST(Candump, ReplayErrorNamesFileAndLine) {
  const std::string path = tempPath("bad");
  {
    std::ofstream o(path);
    o << "(0000000001.000000) can0 101#00\n\n(0000000001.000100) can0 10X#00\n";
  }
  CandumpReplayIo replay(path);
  struct can_frame f;
  double t;
  ASSERT_EQ(replay.readFrame(f, t, 0.0), IoStatus::kFrame);
  try {
    replay.readFrame(f, t, 0.0);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kProtocol);
    EXPECT_EQ(std::string(e.what()), path + ":3: bad hex digit 'X' at position 27 (ID)");
  }
  std::remove(path.c_str());
}

TEST(Candump, ReplayRefusesWhatIsNotALogBeforeReadingIt) {
  // /dev/zero used to be read into memory whole (about 1 GB/s, no newline ever comes).
  struct Case {
    const char* path;
    const char* message;
  };
  const Case cases[] = {
      {"/dev/zero", "/dev/zero: cannot read candump log: it is a character device, not a regular file"},
      {"/", "/: cannot read candump log: it is a directory, not a regular file"},
      {"/nonexistent-dir/x.log", "/nonexistent-dir/x.log: cannot read candump log: No such file or directory"}};
  for (const Case& c : cases) {
    try {
      CandumpReplayIo replay(c.path);
      ADD_FAILURE() << c.path << " accepted";
    } catch (const HalError& e) {
      EXPECT_EQ(e.kind(), HalErrorKind::kConfig);
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
}

TEST(Candump, ALineLongerThanTheBoundIsRefusedWithItsLine) {
  const std::string path = tempPath("long");
  {
    std::ofstream o(path, std::ios::binary);
    o << "(0000000001.000000) can0 101#00\n";
    o << std::string(kMaxCandumpLineBytes, ' ') << "\n";  // at the bound: an ordinary parse error
    o << std::string(1 << 20, '\0');                      // a megabyte of NULs, no newline
  }
  CandumpReplayIo replay(path);
  struct can_frame f;
  double t;
  ASSERT_EQ(replay.readFrame(f, t, 0.0), IoStatus::kFrame);
  try {
    replay.readFrame(f, t, 0.0);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2: expected '(' at position 0 (timestamp)");
  }
  try {
    replay.readFrame(f, t, 0.0);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kProtocol);
    EXPECT_EQ(std::string(e.what()), path + ":3: line longer than 4096 bytes (not a candump log)");
  }
  std::remove(path.c_str());
}

TEST(Candump, AFifoIsReadAsAStream) {
  // `candump -L can0 > fifo` beside `nfbench imu --connect candump:fifo`: the guard must let a
  // pipe through, and the line bound holds there too.
  const std::string path = tempPath("fifo");
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  // The reader stops at the bound and closes its end while the writer may still be writing.
  std::signal(SIGPIPE, SIG_IGN);
  std::thread writer([&] {
    std::ofstream o(path, std::ios::binary);
    for (int i = 0; i < 100; ++i)
      o << formatCandumpLine(frame(0x101, {static_cast<std::uint8_t>(i)}), 1.0 + i, "can0") << "\n";
    o << std::string(10000, 'z');
  });
  {
    CandumpReplayIo replay(path);
    struct can_frame f;
    double t;
    // A pipe is waited on: a timeout of 0 would take only what the writer has already written.
    for (int i = 0; i < 100; ++i) {
      ASSERT_EQ(replay.readFrame(f, t, 10.0), IoStatus::kFrame);
      EXPECT_EQ(f.data[0], i);
    }
    EXPECT_THROW(replay.readFrame(f, t, 10.0), HalError);
  }
  writer.join();
  std::remove(path.c_str());
}

// Seconds since `start`, to show a read came back after its timeout and not much later.
double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(Candump, AFifoWhoseWriterGoesSilentTimesOutAndGoesOnWhenItWritesAgain) {
  // A FIFO writer that went silent used to hang the reader for ever, whatever the plan's
  // read_timeout_s: every wait on the pipe now ends at the read's timeout, as on a silent bus.
  const std::string path = tempPath("silent");
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  constexpr double kTimeout = 0.3;
  {
    // Opened before any writer: the open itself no longer waits for one.
    const auto opened = std::chrono::steady_clock::now();
    CandumpReplayIo replay(path);
    EXPECT_LT(secondsSince(opened), kTimeout);
    struct can_frame f;
    double t;
    auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(replay.readFrame(f, t, kTimeout), IoStatus::kTimeout);  // no writer yet
    EXPECT_GE(secondsSince(start), kTimeout);

    const int w = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    ASSERT_GE(w, 0);
    auto put = [w](const std::string& text) {
      ASSERT_EQ(::write(w, text.data(), text.size()), static_cast<ssize_t>(text.size()));
    };
    put(formatCandumpLine(frame(0x101, {1}), 1.0, "can0") + "\n");
    ASSERT_EQ(replay.readFrame(f, t, kTimeout), IoStatus::kFrame);
    EXPECT_EQ(f.data[0], 1);
    start = std::chrono::steady_clock::now();
    EXPECT_EQ(replay.readFrame(f, t, kTimeout), IoStatus::kTimeout);  // the writer is silent
    const double waited = secondsSince(start);
    EXPECT_GE(waited, kTimeout);
    EXPECT_LT(waited, kTimeout + 5.0);  // bounded by its timeout, not by the writer

    // Half a line, then silence: a timeout, and the half is kept for the rest.
    const std::string line = formatCandumpLine(frame(0x102, {2, 3}), 2.0, "can0");
    put(line.substr(0, 10));
    EXPECT_EQ(replay.readFrame(f, t, kTimeout), IoStatus::kTimeout);
    put(line.substr(10) + "\n");
    ASSERT_EQ(replay.readFrame(f, t, kTimeout), IoStatus::kFrame);
    EXPECT_EQ(f.can_id, 0x102u);
    EXPECT_EQ(f.len, 2);
    EXPECT_EQ(f.data[1], 3);
    EXPECT_DOUBLE_EQ(t, 2.0);

    // The writer closing its end is the end of the log.
    ::close(w);
    EXPECT_EQ(replay.readFrame(f, t, kTimeout), IoStatus::kEndOfStream);
  }
  std::remove(path.c_str());
}

TEST(Candump, ASilentFifoIsAnImuTimeoutAndInterruptEndsAWaitWithoutOne) {
  const std::string path = tempPath("silent-imu");
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  const int w = ::open(path.c_str(), O_RDWR | O_CLOEXEC);  // a writer that never writes
  ASSERT_GE(w, 0);
  {
    CanImuSource source(std::make_unique<CandumpReplayIo>(path), 100.0);
    est::ImuSample s;
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(source.read(s, 0.2), ReadStatus::kTimeout);
    EXPECT_GE(secondsSince(start), 0.2);
  }
  {
    // A read without a limit still ends when another thread interrupts the log.
    CandumpReplayIo replay(path);
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      replay.interrupt();
    });
    struct can_frame f;
    double t;
    EXPECT_EQ(replay.readFrame(f, t, -1.0), IoStatus::kEndOfStream);
    stopper.join();
  }
  ::close(w);
  std::remove(path.c_str());
}

TEST(Candump, RecordingTeesEveryReadFrame) {
  const std::string src = tempPath("src"), rec = tempPath("rec");
  {
    CandumpWriter w(src);
    for (int i = 0; i < 10; ++i)
      w.write(frame(0x100 + static_cast<canid_t>(i % 8), {static_cast<std::uint8_t>(i)}), 5.0 + i);
  }
  {
    CandumpReplayIo replay(src);
    RecordingFrameIo recording(replay, rec);
    struct can_frame f;
    double t;
    while (recording.readFrame(f, t, 0.0) == IoStatus::kFrame) {
    }
    EXPECT_EQ(recording.writer().frames(), 10u);
  }
  std::ifstream a(src), b(rec);
  const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(sa, sb);
  std::remove(src.c_str());
  std::remove(rec.c_str());
}

TEST(Candump, UnwritablePathIsASystemError) {
  try {
    CandumpWriter w("/nonexistent-dir/x.log");
    FAIL();
  } catch (const HalError& e) {
    EXPECT_STREQ(e.what(), "cannot create candump log /nonexistent-dir/x.log: No such file or directory");
  }
}

}  // namespace
}  // namespace nf::hal::can
