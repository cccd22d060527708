// The simulated turntable's Modbus server (TCP and RTU over a pty): a real libmodbus server whose
// registers drive the simulated world's table, with the faults the tests inject (exceptions,
// delays, dropped links, a stuck encoder, a drive fault). About 680 lines because the request
// handler must answer every register of the map as a real drive does; the motion itself is the
// simulated world's.
#include "nf/hal/modbus/sim_turntable_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "nf/core/units.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/modbus_error.h"

namespace nf::hal::modbus {
namespace {

using nf::units::kDegPerRad;
using nf::units::kPi;
constexpr double kFullTurnDeg = 360.0;
constexpr int kListenBacklog = 128;  // a burst of connects waits here, not in SYN retries
// Connections served at once; more are accepted and closed at once. Far above any bench (the
// runner, the GUI, a jog tool, mbpoll), far below the process's descriptor limit.
constexpr std::size_t kMaxClients = 256;
// A frame must be complete this long after its first byte (libmodbus's default byte timeout).
constexpr auto kPartialFrameTimeout = std::chrono::milliseconds(500);
constexpr auto kAcceptPause = std::chrono::milliseconds(100);
constexpr std::size_t kMbapHeaderBytes = 7;
constexpr int kTickUs = 10000;    // watchdog and scheduled-fault resolution (wall time)
constexpr int kRtuBaud = 115200;  // nominal: a pty ignores the line speed
// How long a request waits for the world's lockstep point. The consumer's own requests find it at
// once (the world fills its window while the consumer waits for the reply); a request from another
// thread (a monitor, a GUI) may not, and is then served at the world's current time.
constexpr std::chrono::milliseconds kLockstepWaitLimit{250};

modbus_t* mb(void* p) {
  return static_cast<modbus_t*>(p);
}
modbus_mapping_t* map(void* p) {
  return static_cast<modbus_mapping_t*>(p);
}

[[noreturn]] void systemError(const std::string& what) {
  throw HalError(HalErrorKind::kSystem, "sim turntable: " + what + ": " + std::strerror(errno));
}

// libmodbus's server takes a dotted IPv4 address only (inet_addr: a name such as "localhost"
// becomes INADDR_NONE, i.e. 255.255.255.255): resolve names here and bind what they name.
std::string resolveListenAddress(const std::string& host) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(host.empty() ? nullptr : host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    throw HalError(HalErrorKind::kConfig, "sim turntable: listen address '" + host +
                                              "' does not resolve to an IPv4 address (" + gai_strerror(rc) + ")");
  }
  char text[INET_ADDRSTRLEN] = {0};
  inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr, text, sizeof text);
  freeaddrinfo(found);
  return text;
}

int mapSize(const RegisterProfile& p, RegisterTable table) {
  int hi = -1;
  for (const RegisterSpec* s : p.registers(table)) hi = std::max(hi, int(s->lastAddress()));
  return hi + 1;
}

bool covers(const RegisterSpec& s, std::uint16_t first, int n) {
  return n > 0 && first <= s.lastAddress() && int(s.address) < int(first) + n;
}

// Whether a request acts on or observes the table's motion, and so must be served at the world's
// lockstep point. The heartbeat (watchdog counter only) runs on wall time and does not; neither
// does an emergency stop, which acts at once whatever the lockstep says.
bool needsLockstepPoint(const RegisterProfile& p, std::uint8_t function, std::uint16_t first, int n,
                        const std::uint8_t* req, int length, int off) {
  if (function == function_code::kReadInputRegisters) return true;
  if (function != function_code::kWriteSingleRegister && function != function_code::kWriteMultipleRegisters) {
    return false;
  }
  if (n == 1 && first == p.watchdog_counter.address) return false;
  if (covers(p.command, first, n)) {
    const int at =
        function == function_code::kWriteSingleRegister ? off + 3 : off + 6 + 2 * (p.command.address - first);
    if (at + 1 < length) {
      const auto cmd = static_cast<std::uint16_t>((req[at] << 8) | req[at + 1]);
      if (cmd == static_cast<std::uint16_t>(TurntableCommand::kEmergencyStop)) return false;
    }
  }
  return true;
}

}  // namespace

SimTurntableServer::SimTurntableServer(sim::SimWorld& world, RegisterProfile profile, const std::string& host, int port)
    : world_(world), profile_(std::move(profile)), transport_(Transport::kTcp), host_(resolveListenAddress(host)) {
  // A constructor that throws runs no destructor: what was made so far is released here (a port
  // already taken left the libmodbus context behind).
  try {
    startTcp(port);
  } catch (...) {
    shutdown();
    throw;
  }
}

void SimTurntableServer::startTcp(int port) {
  profile_.validate(profile_.name);
  if (port < 0 || port > 65535) {
    throw HalError(HalErrorKind::kConfig, "sim turntable: port " + std::to_string(port) + " is not in [0, 65535]");
  }
  if (pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) systemError("pipe");
  ctx_ = modbus_new_tcp(host_.c_str(), port);
  if (ctx_ == nullptr) systemError("modbus_new_tcp " + host_);
  modbus_set_slave(mb(ctx_), profile_.unit_id);
  listen_fd_ = modbus_tcp_listen(mb(ctx_), kListenBacklog);
  if (listen_fd_ == -1) systemError("listen on " + host_ + ":" + std::to_string(port));
  fcntl(listen_fd_, F_SETFL, fcntl(listen_fd_, F_GETFL) | O_NONBLOCK);
  sockaddr_in addr{};
  socklen_t len = sizeof addr;
  if (getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) systemError("getsockname");
  port_ = ntohs(addr.sin_port);
  mapping_ =
      modbus_mapping_new(0, 0, mapSize(profile_, RegisterTable::kHolding), mapSize(profile_, RegisterTable::kInput));
  if (mapping_ == nullptr) systemError("modbus_mapping_new");
  watchdog_reference_ = std::chrono::steady_clock::now();
  refreshInputs();
  running_ = true;
  thread_ = std::thread([this] { serveTcp(); });
  watchdog_thread_ = std::thread([this] { watchdogLoop(); });
}

SimTurntableServer::SimTurntableServer(RtuTag, sim::SimWorld& world, RegisterProfile profile)
    : world_(world), profile_(std::move(profile)), transport_(Transport::kRtu) {
  try {
    startRtu();
  } catch (...) {
    shutdown();
    throw;
  }
}

void SimTurntableServer::startRtu() {
  profile_.validate(profile_.name);
  if (pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) systemError("pipe");
  char name[256] = {0};
  if (openpty(&pty_master_, &pty_slave_, name, nullptr, nullptr) != 0) systemError("openpty");
  pty_path_ = name;
  // Raw line on both ends: no echo, no line editing, no CR/LF translation of binary frames. The
  // server keeps the slave open too, so the master never sees a hang-up between clients.
  termios tio{};
  tcgetattr(pty_slave_, &tio);
  cfmakeraw(&tio);
  tcsetattr(pty_slave_, TCSANOW, &tio);
  ctx_ = modbus_new_rtu(pty_path_.c_str(), kRtuBaud, 'N', 8, 1);
  if (ctx_ == nullptr) systemError("modbus_new_rtu " + pty_path_);
  modbus_set_slave(mb(ctx_), profile_.unit_id);
  modbus_set_socket(mb(ctx_), pty_master_);
  mapping_ =
      modbus_mapping_new(0, 0, mapSize(profile_, RegisterTable::kHolding), mapSize(profile_, RegisterTable::kInput));
  if (mapping_ == nullptr) systemError("modbus_mapping_new");
  watchdog_reference_ = std::chrono::steady_clock::now();
  refreshInputs();
  running_ = true;
  thread_ = std::thread([this] { serveRtu(); });
  watchdog_thread_ = std::thread([this] { watchdogLoop(); });
}

SimTurntableServer::~SimTurntableServer() {
  shutdown();
}

void SimTurntableServer::shutdown() noexcept {
  {
    std::lock_guard<std::mutex> lock(watchdog_mutex_);
    running_ = false;
  }
  watchdog_cv_.notify_all();
  wake();
  if (thread_.joinable()) thread_.join();
  if (watchdog_thread_.joinable()) watchdog_thread_.join();
  for (const Client& c : clients_) close(c.fd);
  if (ctx_ != nullptr) {
    modbus_set_socket(mb(ctx_), -1);  // the descriptors are ours to close, not libmodbus's
    modbus_free(mb(ctx_));
  }
  if (mapping_ != nullptr) modbus_mapping_free(map(mapping_));
  for (int fd : {listen_fd_, pty_master_, pty_slave_, wake_pipe_[0], wake_pipe_[1]}) {
    if (fd >= 0) close(fd);
  }
  ctx_ = nullptr;
  mapping_ = nullptr;
  clients_.clear();
  listen_fd_ = pty_master_ = pty_slave_ = wake_pipe_[0] = wake_pipe_[1] = -1;
}

std::string SimTurntableServer::url() const {
  // In the canonical form, so a driver's identity() names the same address the server gives out.
  ModbusUrl url;
  if (transport_ == Transport::kTcp) {
    url.host = host_;
    url.port = port_;
  } else {
    url.transport = ModbusUrl::Transport::kRtu;
    url.device = pty_path_;
    url.baud = kRtuBaud;
  }
  return url.toString();
}

void SimTurntableServer::wake() {
  const char byte = 1;
  [[maybe_unused]] const ssize_t n = write(wake_pipe_[1], &byte, 1);
}

void SimTurntableServer::injectFault(const RequestFault& fault) {
  std::lock_guard<std::mutex> lock(mutex_);
  faults_.push_back(fault);
}

void SimTurntableServer::injectException(int function, int address, std::uint8_t exception_code, int count) {
  RequestFault f;
  f.function = function;
  f.address = address;
  f.action = FaultAction::kException;
  f.exception_code = exception_code;
  f.count = count;
  injectFault(f);
}

void SimTurntableServer::delayReplies(std::chrono::milliseconds delay) {
  std::lock_guard<std::mutex> lock(mutex_);
  faults_.erase(std::remove_if(faults_.begin(), faults_.end(),
                               [](const RequestFault& f) {
                                 return f.action == FaultAction::kDelay && f.function == -1 && f.address == -1;
                               }),
                faults_.end());
  if (delay.count() > 0) {
    RequestFault f;
    f.action = FaultAction::kDelay;
    f.delay = delay;
    faults_.push_back(f);
  }
}

void SimTurntableServer::clearFaults() {
  std::lock_guard<std::mutex> lock(mutex_);
  faults_.clear();
}

void SimTurntableServer::dropConnections() {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::uint64_t target = ++drop_requests_;
  wake();
  cv_.wait(lock, [&] { return drops_done_ >= target || !running_; });
}

void SimTurntableServer::stickEncoder(bool stuck) {
  world_.withTable([&](sim::TableModel& t) { t.setEncoderStuck(stuck); });
}

void SimTurntableServer::scheduleDriveFault(double time_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  drive_fault_time_ = time_s;
}

std::uint64_t SimTurntableServer::requestCount(int function, int address) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = counts_.find({function, address});
  return it == counts_.end() ? 0 : it->second;
}

std::uint64_t SimTurntableServer::refusedConnections() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return refused_connections_;
}

std::size_t SimTurntableServer::clientCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return client_count_;
}

std::uint16_t SimTurntableServer::holdingWord(std::uint16_t address) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const modbus_mapping_t* m = map(mapping_);
  return address < m->nb_registers ? m->tab_registers[address] : 0;
}

void SimTurntableServer::acceptClient() {
  // The whole backlog at once (the listening socket does not block): a burst of connections must
  // not wait in a 16-deep queue, where the kernel drops further SYNs and clients retry for seconds.
  for (int k = 0; k < 256; ++k) {
    const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd < 0) {
      // Out of descriptors: the pending connection stays in the backlog and the listening socket
      // stays readable, so stop polling it for a while instead of spinning.
      if (errno == EMFILE || errno == ENFILE) accept_paused_until_ = std::chrono::steady_clock::now() + kAcceptPause;
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (clients_.size() >= kMaxClients) {
      close(fd);  // refused: the client sees its connection closed at once, the others go on
      ++refused_connections_;
      continue;
    }
    clients_.push_back(Client{fd, {}, {}, 0});
    client_count_ = clients_.size();
  }
}

bool SimTurntableServer::readClient(Client& c) {
  std::uint8_t buf[512];
  const ssize_t n = recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
  if (n == 0) return false;  // EOF
  if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
  if (c.pending.empty()) c.frame_start = std::chrono::steady_clock::now();
  c.pending.insert(c.pending.end(), buf, buf + n);
  // Modbus/TCP frames: the MBAP header's length field (bytes 4-5) counts the unit id and the PDU.
  while (c.pending.size() >= kMbapHeaderBytes) {
    const unsigned protocol = (c.pending[2] << 8) | c.pending[3];
    const std::size_t length = (static_cast<std::size_t>(c.pending[4]) << 8) | c.pending[5];
    if (protocol != 0 || length < 2 || 6 + length > MODBUS_TCP_MAX_ADU_LENGTH) return false;  // not Modbus/TCP
    const std::size_t total = 6 + length;
    if (c.pending.size() < total) break;
    modbus_set_socket(mb(ctx_), c.fd);
    const bool keep = handle(c.fd, c.pending.data(), static_cast<int>(total));
    c.pending.erase(c.pending.begin(), c.pending.begin() + static_cast<std::ptrdiff_t>(total));
    if (!keep) return false;
    c.frame_start = std::chrono::steady_clock::now();
  }
  return true;
}

void SimTurntableServer::serveTcp() {
  // poll, not select: descriptors above FD_SETSIZE (1024) are fine, and the client cap (not the
  // descriptor numbers) bounds the work. Each client's bytes are collected without blocking, so
  // a slow or stuck client delays nobody; the watchdog runs on its own thread.
  std::vector<pollfd> fds;
  while (running_) {
    fds.clear();
    fds.push_back({wake_pipe_[0], POLLIN, 0});
    const bool accepting = std::chrono::steady_clock::now() >= accept_paused_until_;
    fds.push_back({accepting ? listen_fd_ : -1, POLLIN, 0});  // a negative fd is skipped
    for (const Client& c : clients_) fds.push_back({c.fd, POLLIN, 0});
    const int rc = poll(fds.data(), fds.size(), kTickUs / 1000);
    if (rc < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (std::size_t i = 0; i < clients_.size(); ++i) clients_[i].revents = fds[i + 2].revents;
    if (fds[0].revents & POLLIN) {
      char buf[64];
      while (read(wake_pipe_[0], buf, sizeof buf) > 0) {
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (drops_done_ < drop_requests_) {
        for (const Client& c : clients_) close(c.fd);
        clients_.clear();
        client_count_ = 0;
        drops_done_ = drop_requests_;
        cv_.notify_all();
        continue;
      }
    }
    if (fds[1].revents & POLLIN) acceptClient();
    const auto now = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < clients_.size();) {
      Client& c = clients_[i];
      bool keep = true;
      if (c.revents & (POLLIN | POLLHUP | POLLERR)) keep = readClient(c);
      // A frame begun and not completed in time: the client is gone or hostile (one byte every
      // 0.4 s held the old server, which read a frame to its end, for everyone).
      if (keep && !c.pending.empty() && now - c.frame_start > kPartialFrameTimeout) keep = false;
      if (keep) {
        ++i;
      } else {
        close(c.fd);
        std::lock_guard<std::mutex> lock(mutex_);
        clients_.erase(clients_.begin() + static_cast<std::ptrdiff_t>(i));
        client_count_ = clients_.size();
      }
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  drops_done_ = drop_requests_;
  cv_.notify_all();
}

void SimTurntableServer::watchdogLoop() {
  // Its own thread and its own time: whatever a client does to the serving thread (a slow frame,
  // a delayed reply), the watchdog and the scheduled faults are checked every tick.
  while (running_) {
    checkTimedFaults();
    std::unique_lock<std::mutex> lock(watchdog_mutex_);
    watchdog_cv_.wait_for(lock, std::chrono::microseconds(kTickUs), [this] { return !running_; });
  }
}

void SimTurntableServer::serveRtu() {
  std::vector<std::uint8_t> query(MODBUS_RTU_MAX_ADU_LENGTH);
  while (running_) {
    fd_set set;
    FD_ZERO(&set);
    FD_SET(pty_master_, &set);
    FD_SET(wake_pipe_[0], &set);
    timeval tv{0, kTickUs};
    const int rc = select(std::max(pty_master_, wake_pipe_[0]) + 1, &set, nullptr, nullptr, &tv);
    if (rc < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (FD_ISSET(wake_pipe_[0], &set)) {
      char buf[64];
      while (read(wake_pipe_[0], buf, sizeof buf) > 0) {
      }
      std::lock_guard<std::mutex> lock(mutex_);
      drops_done_ = drop_requests_;  // a serial line has no connection to drop
      cv_.notify_all();
    }
    if (FD_ISSET(pty_master_, &set)) {
      const int n = modbus_receive(mb(ctx_), query.data());
      if (n == -1) {
        modbus_flush(mb(ctx_));  // bad CRC or a partial frame: resynchronise on the next silence
      } else if (n > 0) {
        handle(pty_master_, query.data(), n);
      }
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  drops_done_ = drop_requests_;
  cv_.notify_all();
}

std::optional<RequestFault> SimTurntableServer::matchFault(std::uint8_t function, std::uint16_t first, int n) {
  // Caller holds mutex_. Delays are applied by handle() separately; this returns the first
  // non-delay rule that matches and consumes one of its uses.
  for (auto it = faults_.begin(); it != faults_.end(); ++it) {
    if (it->action == FaultAction::kDelay) continue;
    const bool fn_ok = it->function < 0 || it->function == function;
    const bool addr_ok = it->address < 0 || (n > 0 && it->address >= first && it->address < int(first) + n);
    if (!fn_ok || !addr_ok) continue;
    RequestFault hit = *it;
    if (it->count > 0 && --it->count == 0) faults_.erase(it);
    return hit;
  }
  return std::nullopt;
}

bool SimTurntableServer::handle(int fd, const std::uint8_t* req, int length) {
  (void)fd;
  modbus_t* ctx = mb(ctx_);
  const int off = modbus_get_header_length(ctx);
  if (length < off + 1) return true;
  const int unit = req[off - 1];
  const std::uint8_t function = req[off];
  auto word = [&](int i) { return static_cast<std::uint16_t>((req[i] << 8) | req[i + 1]); };
  std::uint16_t first = length >= off + 3 ? word(off + 1) : 0;
  int n = 0;
  if ((function == function_code::kReadHoldingRegisters || function == function_code::kReadInputRegisters ||
       function == function_code::kWriteMultipleRegisters) &&
      length >= off + 5) {
    n = word(off + 3);
  } else if (function == function_code::kWriteSingleRegister) {
    n = 1;
  }

  std::chrono::milliseconds delay{0};
  std::optional<RequestFault> fault;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (int a = first; a < int(first) + n && a < 65536; ++a) ++counts_[{function, a}];
    for (const RequestFault& f : faults_) {
      const bool fn_ok = f.function < 0 || f.function == function;
      const bool addr_ok = f.address < 0 || (n > 0 && f.address >= first && f.address < int(first) + n);
      if (f.action == FaultAction::kDelay && fn_ok && addr_ok) delay += f.delay;
    }
    fault = matchFault(function, first, n);
  }
  checkTimedFaults();
  if (transport_ == Transport::kTcp && unit != profile_.unit_id) {
    modbus_reply_exception(ctx, req, exception_code::kGatewayTargetFailed);
    return true;
  }
  if (fault && fault->action == FaultAction::kIgnore) return true;
  if (fault && fault->action == FaultAction::kDrop) return transport_ == Transport::kRtu;
  if (delay.count() > 0) std::this_thread::sleep_for(delay);
  if (fault && fault->action == FaultAction::kException) {
    modbus_reply_exception(ctx, req, fault->exception_code);
    return true;
  }
  if (needsLockstepPoint(profile_, function, first, n, req, length, off)) {
    if (!world_.awaitLockstepPoint(kLockstepWaitLimit)) ++lockstep_misses_;
  }

  std::lock_guard<std::mutex> lock(mutex_);
  modbus_mapping_t* m = map(mapping_);
  switch (function) {
    case function_code::kReadHoldingRegisters:
      modbus_reply(ctx, req, length, m);
      return true;
    case function_code::kReadInputRegisters:
      refreshInputs();
      modbus_reply(ctx, req, length, m);
      return true;
    case function_code::kWriteSingleRegister:
    case function_code::kWriteMultipleRegisters: {
      if (n < 1 || int(first) + n > m->nb_registers) {
        modbus_reply(ctx, req, length, m);  // libmodbus answers the out-of-map address itself
        return true;
      }
      std::vector<std::uint16_t> values(static_cast<std::size_t>(n));
      if (function == function_code::kWriteSingleRegister) {
        values[0] = word(off + 3);
      } else {
        if (length < off + 6 + 2 * n) {
          modbus_reply_exception(ctx, req, exception_code::kIllegalDataValue);
          return true;
        }
        for (int i = 0; i < n; ++i) values[static_cast<std::size_t>(i)] = word(off + 6 + 2 * i);
      }
      std::uint8_t exception = 0;
      // The state changes before the reply goes out, so a client that reads right after its write
      // is answered never sees the old state.
      if (!applyWrite(function, first, values.data(), n, &exception)) {
        modbus_reply_exception(ctx, req, exception);
      } else {
        modbus_reply(ctx, req, length, m);
      }
      return true;
    }
    default:
      modbus_reply_exception(ctx, req, exception_code::kIllegalFunction);
      return true;
  }
}

bool SimTurntableServer::applyWrite(std::uint8_t function, std::uint16_t first, const std::uint16_t* values, int n,
                                    std::uint8_t* exception) {
  (void)function;
  modbus_mapping_t* m = map(mapping_);
  std::vector<std::uint16_t> regs(m->tab_registers, m->tab_registers + m->nb_registers);
  std::copy(values, values + n, regs.begin() + first);
  const WordOrder order = profile_.word_order;
  auto value = [&](const RegisterSpec& s) { return decode(s, order, &regs[s.address]); };
  const auto now = std::chrono::steady_clock::now();

  if (covers(profile_.accel_limit_deg_s2, first, n)) {
    const double accel = value(profile_.accel_limit_deg_s2) / kDegPerRad;
    if (!world_.withTable([&](sim::TableModel& t) { return t.setAccelLimit(accel); })) {
      *exception = exception_code::kIllegalDataValue;
      return false;
    }
  }
  bool accepted_command = false;
  if (covers(profile_.command, first, n)) {
    const auto cmd = static_cast<TurntableCommand>(regs[profile_.command.address]);
    std::uint8_t refusal = 0;
    world_.withTable([&](sim::TableModel& t) {
      switch (cmd) {
        case TurntableCommand::kNone:
          return;
        case TurntableCommand::kMove: {
          const double deg = value(profile_.target_position_deg);
          if (!(deg >= 0.0 && deg < kFullTurnDeg)) {
            refusal = exception_code::kIllegalDataValue;
            return;
          }
          const double rad = std::min(deg / kDegPerRad, std::nextafter(2.0 * kPi, 0.0));
          if (!t.commandMove(rad)) refusal = exception_code::kServerDeviceFailure;
          break;
        }
        case TurntableCommand::kRun: {
          const double rate = value(profile_.target_rate_deg_s) / kDegPerRad;
          if (!(std::abs(rate) <= t.dynamics().max_rate)) {
            refusal = exception_code::kIllegalDataValue;
            return;
          }
          if (!t.commandRate(rate)) refusal = exception_code::kServerDeviceFailure;
          break;
        }
        case TurntableCommand::kStop:
          t.commandStop();
          break;
        case TurntableCommand::kEmergencyStop:
          t.emergencyStop();
          break;
        case TurntableCommand::kClearFault:
          t.clearFault();
          break;
        case TurntableCommand::kHome:
          if (!t.home()) refusal = exception_code::kServerDeviceFailure;
          break;
        default:
          refusal = exception_code::kIllegalDataValue;
          return;
      }
      if (refusal == 0) accepted_command = true;
    });
    if (refusal != 0) {
      *exception = refusal;
      return false;
    }
  }
  if (covers(profile_.watchdog_counter, first, n)) {
    const auto counter = regs[profile_.watchdog_counter.address];
    if (counter != last_watchdog_counter_) {
      last_watchdog_counter_ = counter;
      watchdog_reference_ = now;
    }
  }
  if (covers(profile_.watchdog_timeout, first, n)) watchdog_reference_ = now;
  if (accepted_command) {
    ++command_ack_;
    watchdog_reference_ = now;
  }
  std::copy(regs.begin(), regs.end(), m->tab_registers);
  refreshInputs();
  return true;
}

void SimTurntableServer::refreshInputs() {
  // Caller holds mutex_ (or is the constructor).
  const sim::TableState st = world_.tableState();
  modbus_mapping_t* m = map(mapping_);
  const WordOrder order = profile_.word_order;
  auto put = [&](const RegisterSpec& s, double v) {
    try {
      encode(s, order, v, &m->tab_input_registers[s.address]);
    } catch (const HalError&) {
      // A value the map's type cannot hold (a scaled int16 rate past its range) keeps the last one.
    }
  };
  put(profile_.position_deg, st.position * kDegPerRad);
  put(profile_.rate_deg_s, st.rate * kDegPerRad);
  put(profile_.status, st.flags);
  put(profile_.fault_code, static_cast<double>(st.fault));
  put(profile_.encoder_counts, st.encoder_counts);
  put(profile_.command_ack, command_ack_);
  if (profile_.latched_position_deg && profile_.latched_sync_counter) {
    const SyncLatch latch = world_.syncLatch();
    put(*profile_.latched_position_deg, latch.position * kDegPerRad);
    put(*profile_.latched_sync_counter, latch.sync_counter);
  }
}

void SimTurntableServer::checkTimedFaults() {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  const modbus_mapping_t* m = map(mapping_);
  const auto timeout_ms = m->tab_registers[profile_.watchdog_timeout.address];
  world_.withTable([&](sim::TableModel& t) {
    if (drive_fault_time_ && t.time() >= *drive_fault_time_) {
      t.raiseFault(TurntableFault::kDriveFault);
      drive_fault_time_.reset();
    }
    const sim::TableState st = t.state();
    const bool moving = st.rate != 0.0 || (st.flags & status_bit::kMoving) != 0;
    if (timeout_ms == 0 || !moving) {
      watchdog_reference_ = now;
      return;
    }
    if (st.fault == TurntableFault::kNone && now - watchdog_reference_ > std::chrono::milliseconds(timeout_ms)) {
      t.raiseFault(TurntableFault::kWatchdog);
    }
  });
}

}  // namespace nf::hal::modbus
