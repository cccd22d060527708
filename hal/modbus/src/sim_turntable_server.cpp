// The simulated turntable's Modbus server, its transports and lifecycle: TCP (many clients, each
// frame collected without blocking) and RTU over a pty, start and orderly shutdown. Answering a
// request is sim_turntable_requests.cpp; injected faults and the watchdog sim_turntable_faults.cpp.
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
#include <cstring>

#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "sim_server_detail.h"

namespace nf::hal::modbus {
namespace {

using sim_server::kTickUs;
using sim_server::map;
using sim_server::mb;
constexpr int kListenBacklog = 128;  // a burst of connects waits here, not in SYN retries
// Connections served at once; more are accepted and closed at once. Far above any bench (the
// runner, the GUI, a jog tool, mbpoll), far below the process's descriptor limit.
constexpr std::size_t kMaxClients = 256;
// A frame must be complete this long after its first byte (libmodbus's default byte timeout).
constexpr auto kPartialFrameTimeout = std::chrono::milliseconds(500);
constexpr auto kAcceptPause = std::chrono::milliseconds(100);
constexpr std::size_t kMbapHeaderBytes = 7;
constexpr int kRtuBaud = 115200;  // nominal: a pty ignores the line speed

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

}  // namespace nf::hal::modbus
