#pragma once
// The simulated turntable: a libmodbus server (TCP, several clients at once, or RTU over a
// pseudo-terminal) that serves a RegisterProfile's map over the simulated world's TableModel.
// Everything a real drive does at the register level is here: commands written as targets then
// `command`, `command_ack` counting accepted commands, exception responses for refused or bad
// values, the watchdog and the e-stop latch (the table model holds the latch).
//
// Replies to refused commands (docs/turntable-modbus.md "Errors"):
//   * a target out of range (position outside [0, 360), |rate| above the table's limit, accel <= 0
//     or above its limit, an unknown command value) -> exception 3 illegal data value;
//   * a motion command while a fault or e-stop is latched -> exception 4 server device failure;
//   * a request for another unit id (TCP) -> exception 11 gateway target failed to respond
//     (RTU: no reply, as on a shared bus); registers outside the map -> exception 2.
//
// Watchdog: measured in WALL time here (host liveness is a wall-clock fact, while the table's
// motion runs on the world's virtual clock). When `watchdog_timeout_ms` != 0 and
// `watchdog_counter` has not changed for that long while the table moves, the server raises
// TurntableFault::kWatchdog (the table brakes and latches the fault). The timer restarts when the
// table starts moving and at each counter change. The watchdog has its own thread: no client can
// delay it (a slow client, a delayed reply). TCP: at most 256 clients (more are closed at once),
// each frame complete within 0.5 s of its first byte or the client is closed.
//
// Timing (SimWorldConfig::timing enabled): a request that needs the lockstep point also draws its
// round trip from the world (SimWorld::beginRequest), and a status read reports the encoder as it
// was when the request reached the controller.
//
// Time: the server never advances the world's clock; whoever owns the world calls nextSample()
// (the IMU emulator, a test, or `nfbench sim-turntable`'s pacer).
//
// Thread-safety: the server runs on its own thread from construction to destruction; the fault
// injection and observation methods may be called from any thread.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "nf/hal/modbus/register_profile.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::hal::modbus {

/// What the server does with a request that matches a RequestFault.
enum class FaultAction {
  kException,  ///< answer with `exception_code`, change nothing
  kDelay,      ///< wait `delay` (wall time), then serve normally
  kDrop,       ///< close the client's connection without an answer or any effect (TCP; RTU: kIgnore)
  kIgnore,     ///< read the request and never answer it (the client times out)
};

struct RequestFault {
  int function = -1;  ///< Modbus function code, -1 any
  int address = -1;   ///< a register address the request must cover, -1 any
  FaultAction action = FaultAction::kException;
  std::uint8_t exception_code = 4;
  std::chrono::milliseconds delay{0};
  int count = -1;  ///< how many matching requests it applies to, -1 forever
};

class SimTurntableServer {
 public:
  enum class Transport { kTcp, kRtu };

  /// TCP: binds `host:port` (port 0 = an ephemeral port, see port()) and starts serving.
  /// Throws HalError(kSystem) when it cannot bind.
  SimTurntableServer(sim::SimWorld& world, RegisterProfile profile = RegisterProfile::defaults(),
                     const std::string& host = "127.0.0.1", int port = 0);
  /// RTU over a fresh pseudo-terminal pair (openpty); clients open ptyPath().
  struct RtuTag {};
  SimTurntableServer(RtuTag, sim::SimWorld& world, RegisterProfile profile = RegisterProfile::defaults());
  ~SimTurntableServer();
  SimTurntableServer(const SimTurntableServer&) = delete;
  SimTurntableServer& operator=(const SimTurntableServer&) = delete;

  Transport transport() const { return transport_; }
  const std::string& host() const { return host_; }
  int port() const { return port_; }
  const std::string& ptyPath() const { return pty_path_; }
  /// A URL for ModbusTurntable: tcp://127.0.0.1:PORT or rtu:/dev/pts/N?baud=115200&parity=N.
  std::string url() const;
  const RegisterProfile& profile() const { return profile_; }

  // --- fault injection ---
  void injectFault(const RequestFault& fault);
  /// Answer requests of `function` covering `address` with `exception_code`.
  void injectException(int function, int address, std::uint8_t exception_code, int count = -1);
  /// Delay every reply by `delay` (0 removes the delay rule).
  void delayReplies(std::chrono::milliseconds delay);
  void clearFaults();
  /// Close every client connection now; returns once they are closed (TCP).
  void dropConnections();
  void stickEncoder(bool stuck);
  /// Raise TurntableFault::kDriveFault once the table's virtual time reaches `time_s`.
  void scheduleDriveFault(double time_s);

  // --- observation (tests) ---
  /// Requests received with `function` that covered `address` (counted before any fault applies).
  std::uint64_t requestCount(int function, int address) const;
  /// Requests that gave up waiting for the world's lockstep point and were served at its current
  /// time (0 in a deterministic run: a non-zero count says why two runs could differ).
  std::uint64_t lockstepMisses() const { return lockstep_misses_; }
  std::size_t clientCount() const;
  /// TCP connections closed at once because the server already had its maximum of clients.
  std::uint64_t refusedConnections() const;
  /// A holding register's raw word.
  std::uint16_t holdingWord(std::uint16_t address) const;

 private:
  struct Client {
    int fd = -1;
    std::vector<std::uint8_t> pending;  // bytes of a frame not yet complete
    std::chrono::steady_clock::time_point frame_start;
    short revents = 0;
  };
  void serveTcp();
  void serveRtu();
  void acceptClient();
  bool readClient(Client& c);  // false: close the client
  void watchdogLoop();
  void wake();
  // One request: returns false when the client must be closed.
  bool handle(int fd, const std::uint8_t* req, int length);
  bool applyWrite(std::uint8_t function, std::uint16_t address, const std::uint16_t* values, int n,
                  std::uint8_t* exception);
  /// The input registers from the table as it is now, or as it was at true time `sampled_at`
  /// (the lab's timing: the encoder read when the request reached the controller).
  void refreshInputs(std::optional<double> sampled_at = std::nullopt);
  void checkTimedFaults();
  std::optional<RequestFault> matchFault(std::uint8_t function, std::uint16_t first, int n);

  sim::SimWorld& world_;
  RegisterProfile profile_;
  Transport transport_;
  std::string host_;
  int port_ = 0;
  std::string pty_path_;
  void startTcp(int port);
  void startRtu();
  /// Stops the threads and releases every descriptor and libmodbus object made so far; the
  /// destructor, and a constructor that throws.
  void shutdown() noexcept;

  int pty_master_ = -1;
  int pty_slave_ = -1;
  void* ctx_ = nullptr;      // modbus_t*, kept opaque so users need no libmodbus headers
  void* mapping_ = nullptr;  // modbus_mapping_t*
  int listen_fd_ = -1;
  int wake_pipe_[2] = {-1, -1};
  std::vector<Client> clients_;  // the serving thread's; changes under mutex_ (clientCount)
  std::chrono::steady_clock::time_point accept_paused_until_;
  std::thread thread_;
  std::thread watchdog_thread_;
  std::mutex watchdog_mutex_;
  std::condition_variable watchdog_cv_;
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> lockstep_misses_{0};

  mutable std::mutex mutex_;  // guards everything below and the mapping
  std::condition_variable cv_;
  std::vector<RequestFault> faults_;
  std::optional<double> drive_fault_time_;
  std::map<std::pair<int, int>, std::uint64_t> counts_;
  std::uint64_t drop_requests_ = 0;
  std::uint64_t drops_done_ = 0;
  std::size_t client_count_ = 0;
  std::uint64_t refused_connections_ = 0;
  std::uint16_t command_ack_ = 0;
  std::uint16_t last_watchdog_counter_ = 0;
  std::chrono::steady_clock::time_point watchdog_reference_;
};

}  // namespace nf::hal::modbus
