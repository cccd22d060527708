// The driver against a misbehaving Modbus/TCP server of its own (a loopback socket answering with
// crafted bytes): a reply trickled one byte at a time is bounded by the response timeout, and a
// reply to another request (transaction id, protocol id, unit id, function code, byte count, a
// write's echo) is refused.
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "modbus_error_of.h"
#include "nf/hal/modbus/modbus_error.h"
#include "nf/hal/modbus/modbus_turntable.h"

namespace nf::hal::modbus {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

// The correct reply to a request (MBAP header and PDU), as the Modbus specification has it: a read
// answers zeros, a write echoes its address and value (function 6) or count (function 16).
Bytes correctReply(const Bytes& req) {
  const std::uint8_t function = req[7];
  Bytes pdu = {function};
  if (function == function_code::kReadInputRegisters || function == function_code::kReadHoldingRegisters) {
    const int count = (req[10] << 8) | req[11];
    pdu.push_back(static_cast<std::uint8_t>(2 * count));
    pdu.insert(pdu.end(), static_cast<std::size_t>(count) * 2, 0);
  } else {
    pdu.insert(pdu.end(), req.begin() + 8, req.begin() + 12);
  }
  // The request's transaction id, protocol id and unit id; the reply's own length.
  Bytes out = {req[0],
               req[1],
               req[2],
               req[3],
               static_cast<std::uint8_t>((pdu.size() + 1) >> 8),
               static_cast<std::uint8_t>((pdu.size() + 1) & 0xFF),
               req[6]};
  for (const std::uint8_t b : pdu) out.push_back(b);
  return out;
}

// Serves one client at a time on an ephemeral loopback port: reads each request (by its MBAP
// length), answers `reply(request)`, one byte per `byte_gap` when that is set.
class FakeServer {
 public:
  explicit FakeServer(std::function<Bytes(const Bytes&)> reply) : reply_(std::move(reply)) {
    listen_fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(listen_fd_, 4) != 0) {
      throw std::runtime_error("fake server: bind/listen failed");
    }
    socklen_t len = sizeof a;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { loop(); });
  }
  ~FakeServer() {
    stop_ = true;
    thread_.join();
    close(listen_fd_);
  }
  FakeServer(const FakeServer&) = delete;
  FakeServer& operator=(const FakeServer&) = delete;
  std::string url() const { return "tcp://127.0.0.1:" + std::to_string(port_); }
  std::chrono::milliseconds byte_gap{0};

 private:
  bool readable(int fd) const {
    pollfd p{fd, POLLIN, 0};
    return poll(&p, 1, 20) > 0;
  }
  bool readAll(int fd, std::uint8_t* dst, std::size_t n) {
    for (std::size_t got = 0; got < n;) {
      if (stop_) return false;
      if (!readable(fd)) continue;
      const ssize_t r = recv(fd, dst + got, n - got, 0);
      if (r <= 0) return false;
      got += static_cast<std::size_t>(r);
    }
    return true;
  }
  void serve(int fd) {
    for (;;) {
      Bytes req(7);
      if (!readAll(fd, req.data(), 7)) return;
      const std::size_t rest = static_cast<std::size_t>((req[4] << 8) | req[5]) - 1;
      req.resize(7 + rest);
      if (!readAll(fd, req.data() + 7, rest)) return;
      const Bytes out = reply_(req);
      for (std::size_t i = 0; i < out.size(); ++i) {
        if (byte_gap.count() == 0) {
          if (send(fd, out.data(), out.size(), MSG_NOSIGNAL) < 0) return;
          break;
        }
        if (stop_ || send(fd, &out[i], 1, MSG_NOSIGNAL) < 0) return;
        std::this_thread::sleep_for(byte_gap);
      }
    }
  }
  void loop() {
    while (!stop_) {
      if (!readable(listen_fd_)) continue;
      const int fd = accept(listen_fd_, nullptr, nullptr);
      if (fd < 0) continue;
      serve(fd);
      close(fd);
    }
  }

  std::function<Bytes(const Bytes&)> reply_;
  int listen_fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

ModbusTurntableOptions options() {
  ModbusTurntableOptions o;
  o.connect_timeout = std::chrono::milliseconds(500);
  o.response_timeout = std::chrono::milliseconds(300);
  o.reconnect_initial_backoff = std::chrono::milliseconds(5);
  o.reconnect_max_backoff = std::chrono::milliseconds(20);
  o.reconnect_attempts = 2;
  o.read_reconnects = false;
  o.stop_on_close = false;  // the fake table has nothing to stop
  return o;
}

using testing::modbusError;

TEST(ModbusBadReplies, TheServerAsWrittenIsBelieved) {
  // The fake's correct replies are taken: the refusals below are of the changes alone.
  FakeServer server(correctReply);
  ModbusTurntable t(server.url(), RegisterProfile::defaults(), options());
  t.connect();
  EXPECT_EQ(t.status().command_ack, 0);
  t.stop();
  t.moveTo(1.0);
}

TEST(ModbusBadReplies, ATrickledReplyIsBoundedByTheResponseTimeout) {
  // The status block's reply is 35 bytes: one every 100 ms is 3.5 s, while each byte arrives well
  // within the 300 ms response timeout, which is what a byte timeout measures.
  FakeServer server(correctReply);
  ModbusTurntable t(server.url(), RegisterProfile::defaults(), options());
  t.connect();
  server.byte_gap = std::chrono::milliseconds(100);
  const auto t0 = Clock::now();
  const ModbusError e = modbusError([&] { t.status(); });
  const double took_s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(e.kind(), HalErrorKind::kTimeout) << e.what();
  // At least the timeout; at most it plus a scheduling margin of a loaded 2-core machine, far
  // below the 3.5 s the trickle takes.
  EXPECT_GE(took_s, 0.29);
  EXPECT_LT(took_s, 0.9);
}

// CRC-16/MODBUS (poly 0xA001 reflected, init 0xFFFF; MODBUS over Serial Line v1.02 §6.2.2),
// written here from the specification, not taken from the driver or libmodbus.
std::uint16_t crc16(const Bytes& b) {
  std::uint16_t crc = 0xFFFF;
  for (const std::uint8_t byte : b) {
    crc ^= byte;
    for (int i = 0; i < 8; ++i) crc = (crc & 1) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001) : crc >> 1;
  }
  return crc;
}

TEST(ModbusBadReplies, ATrickledRtuReplyIsBoundedByTheResponseTimeout) {
  // A serial device on a pseudo-terminal answering a read of N registers correctly (unit, function,
  // byte count, zeros, CRC low byte first), one byte every 100 ms: 31 bytes for the status block.
  int master = -1;
  int slave = -1;
  char name[256] = {};
  ASSERT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);
  termios tio{};
  tcgetattr(slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(slave, TCSANOW, &tio);
  std::atomic<bool> stop{false};
  std::atomic<int> gap_ms{0};
  std::thread device([&] {
    while (!stop) {
      Bytes req;
      while (!stop && req.size() < 8) {
        pollfd p{master, POLLIN, 0};
        if (poll(&p, 1, 20) <= 0) continue;
        std::uint8_t buf[64];
        const ssize_t n = read(master, buf, sizeof buf);
        if (n > 0) req.insert(req.end(), buf, buf + n);
      }
      if (req.size() < 8) return;
      const int count = (req[4] << 8) | req[5];
      Bytes reply = {req[0], req[1], static_cast<std::uint8_t>(count * 2)};
      reply.insert(reply.end(), static_cast<std::size_t>(count) * 2, 0);
      const std::uint16_t crc = crc16(reply);
      reply.push_back(static_cast<std::uint8_t>(crc & 0xFF));
      reply.push_back(static_cast<std::uint8_t>(crc >> 8));
      if (gap_ms == 0) {
        if (write(master, reply.data(), reply.size()) != static_cast<ssize_t>(reply.size())) return;
        continue;
      }
      for (const std::uint8_t b : reply) {
        if (stop || write(master, &b, 1) != 1) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms));
      }
    }
  });
  {
    ModbusTurntable t(std::string("rtu:") + name, RegisterProfile::defaults(), options());
    t.connect();
    EXPECT_EQ(t.status().command_ack, 0);  // the fake device answers as written
    gap_ms = 100;
    const auto t0 = Clock::now();
    const ModbusError e = modbusError([&] { t.status(); });
    const double took_s = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_EQ(e.kind(), HalErrorKind::kTimeout) << e.what();
    EXPECT_GE(took_s, 0.29);
    EXPECT_LT(took_s, 0.9);  // the trickle takes 3.1 s
  }
  stop = true;
  device.join();
  close(slave);
  close(master);
}

struct BadCase {
  const char* name;
  std::function<void(Bytes&)> spoil;
  const char* why;
};

TEST(ModbusBadReplies, AReplyToAnotherRequestIsRefused) {
  const std::vector<BadCase> cases = {
      {"transaction id", [](Bytes& r) { r[1] ^= 0x55; }, "bad reply: transaction id"},
      {"protocol id", [](Bytes& r) { r[3] = 1; }, "bad reply: protocol id 1, expected 0 (Modbus)"},
      {"unit id", [](Bytes& r) { r[6] = 7; }, "bad reply: unit id 7, expected 1"},
      {"function code", [](Bytes& r) { r[7] = function_code::kReadHoldingRegisters; }, "bad reply"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    FakeServer server([&c](const Bytes& req) {
      Bytes r = correctReply(req);
      c.spoil(r);
      return r;
    });
    ModbusTurntable t(server.url(), RegisterProfile::defaults(), options());
    t.connect();
    const ModbusError e = modbusError([&] { t.status(); });
    EXPECT_EQ(e.kind(), HalErrorKind::kProtocol) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.why), std::string::npos) << e.what();
    EXPECT_EQ(e.unitId(), 1);
  }
}

TEST(ModbusBadReplies, AWriteWhoseEchoDiffersIsRefused) {
  // A stop written to the command register (function 6) answered with another register's echo.
  FakeServer server([](const Bytes& req) {
    Bytes r = correctReply(req);
    if (req[7] == function_code::kWriteSingleRegister) r[9] ^= 0x01;
    return r;
  });
  ModbusTurntable t(server.url(), RegisterProfile::defaults(), options());
  t.connect();
  const ModbusError e = modbusError([&] { t.stop(); });
  EXPECT_EQ(e.kind(), HalErrorKind::kProtocol) << e.what();
  EXPECT_NE(std::string(e.what()).find("write single register 'command'"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("bad reply: the echo does not match the request"), std::string::npos)
      << e.what();
}

TEST(ModbusBadReplies, AReadWithTheWrongByteCountIsRefused) {
  FakeServer server([](const Bytes& req) {
    Bytes r = correctReply(req);
    if (req[7] == function_code::kReadInputRegisters) {
      r[8] = static_cast<std::uint8_t>(r[8] - 2);  // one register less, and the bytes to match
      r.resize(r.size() - 2);
      r[5] = static_cast<std::uint8_t>(r[5] - 2);
    }
    return r;
  });
  ModbusTurntable t(server.url(), RegisterProfile::defaults(), options());
  t.connect();
  const ModbusError e = modbusError([&] { t.status(); });
  EXPECT_EQ(e.kind(), HalErrorKind::kProtocol) << e.what();
  EXPECT_NE(std::string(e.what()).find("12 registers in the reply"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace nf::hal::modbus
