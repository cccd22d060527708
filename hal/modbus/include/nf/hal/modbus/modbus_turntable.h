#pragma once
// The turntable over Modbus TCP or RTU (libmodbus client), register map from a RegisterProfile.
//
// Threading (the Turntable contract): every method blocks on the network, for at most the response
// timeout per transaction, or the reconnect backoff; call them from the bench's worker thread,
// never from a UI thread. Methods other than emergencyStop() are not re-entrant: one worker owns
// the driver.
//   * TCP: the driver keeps two libmodbus contexts, i.e. two TCP connections to the device. The
//     worker's calls use the main one; emergencyStop() and the heartbeat use the auxiliary one,
//     under their own lock, so an e-stop goes out at once even while the worker is blocked waiting
//     for a reply (the device must accept two clients; the simulated server does).
//   * RTU: one serial line cannot carry two conversations, so all calls share the bus under one
//     mutex held per transaction (never across a whole method): an e-stop waits for at most the
//     transaction in flight, i.e. one response timeout.
//
// Errors are ModbusError (a HalError): exception responses -> kDeviceException with the code;
// no reply -> kTimeout; link down -> kConnection; bad reply -> kProtocol; bad value or URL ->
// kConfig (nothing sent). Each names the function, the register, its address and the unit.
//
// The response timeout bounds the whole reply, not the wait for its first byte: a device that
// trickles its answer one byte at a time times out like a silent one. A reply is believed only when
// it answers the request: over TCP its transaction id, protocol id, unit id, function code, byte
// count and (for a write) the echoed address and value or count must match, over RTU its unit id,
// function code, CRC and length (libmodbus checks those); anything else is kProtocol.
//
// Retries: a command (any write) is never retried; when one fails the caller learns it and decides
// (after a timeout the device may or may not have executed it). A failed link is closed; the next
// call reconnects, up to `reconnect_attempts` times with exponential backoff. A read (status())
// that finds the link broken reconnects and reads once more when `read_reconnects` is set.
//
// Watchdog: setHeartbeat(true) writes the profile's watchdog_timeout_ms to the device and starts a
// thread that increments `watchdog_counter` every heartbeat_period_ms; setHeartbeat(false) stops
// it and writes 0 (watchdog disarmed). So the device stops the table if the host dies mid-trial.
//
// disconnect() and the destructor command stop first when connect() was called and `stop_on_close`
// is set (reconnecting once if the link broke meanwhile), then disarm the watchdog and close.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "nf/hal/device_url.h"
#include "nf/hal/modbus/register_profile.h"
#include "nf/hal/turntable.h"

namespace nf::hal::modbus {

struct ModbusTurntableOptions {
  std::chrono::milliseconds connect_timeout{1000};
  std::chrono::milliseconds response_timeout{500};
  std::chrono::milliseconds reconnect_initial_backoff{50};  ///< doubled after each failed attempt
  std::chrono::milliseconds reconnect_max_backoff{2000};
  int reconnect_attempts = 4;  ///< connect attempts per reconnect before kConnection
  bool read_reconnects = true;
  bool stop_on_close = true;
};

class ModbusTurntable final : public Turntable {
 public:
  /// Nothing is sent until connect(). Throws HalError(kConfig) for a bad URL or profile.
  ModbusTurntable(const std::string& url, RegisterProfile profile = RegisterProfile::defaults(),
                  ModbusTurntableOptions options = {});
  ModbusTurntable(const ModbusUrl& url, RegisterProfile profile, ModbusTurntableOptions options);
  ~ModbusTurntable() override;

  void connect() override;
  void disconnect() override;
  bool isConnected() const override;

  void moveTo(double angle_rad) override;
  void runAtRate(double rate_rad_s) override;
  void stop() override;
  void emergencyStop() override;
  void clearFault() override;
  void setAccelLimit(double accel_rad_s2) override;
  TurntableStatus status() override;
  void setHeartbeat(bool enabled) override;
  std::string identity() const override;
  std::uint64_t linkLosses() const override { return link_losses_.load(); }

  void home() override;
  const RegisterProfile& profile() const { return profile_; }
  int unitId() const { return unit_id_; }
  /// Heartbeat writes that failed since construction, and the last failure's message.
  std::uint64_t heartbeatFailures() const { return heartbeat_failures_.load(); }
  std::string lastHeartbeatError() const;

 private:
  struct Channel;
  void openChannel(Channel& ch);
  // Reconnects a closed channel with backoff; refuses (kConnection) before connect() unless `force`.
  void ensureConnected(Channel& ch, bool force = false);
  void closeChannel(Channel& ch);
  Channel& auxChannel();
  void readBlock(Channel& ch, RegisterTable table, std::uint16_t first, int count, std::uint16_t* dst,
                 const std::string& what);
  // One Modbus/TCP transaction framed here (libmodbus 3.1 checks neither the unit id nor, fully, the
  // protocol id of a TCP reply): sends `data` after the function code, returns the reply's bytes
  // after its function code once every field of the header answers the request.
  std::vector<std::uint8_t> tcpTransaction(Channel& ch, std::uint8_t function, const std::vector<std::uint8_t>& data,
                                           const std::string& what, const std::string& register_name,
                                           std::uint16_t address);
  void writeRegister(Channel& ch, const RegisterSpec& spec, double value);
  void command(Channel& ch, TurntableCommand cmd);
  [[noreturn]] void throwTransactionError(Channel& ch, int err, std::uint8_t function, const std::string& what,
                                          const std::string& register_name, std::uint16_t address);
  void heartbeatLoop();
  void stopHeartbeatThread();

  ModbusUrl url_;
  RegisterProfile profile_;
  ModbusTurntableOptions options_;
  int unit_id_;
  std::unique_ptr<Channel> main_;
  std::unique_ptr<Channel> aux_;  // TCP only; RTU uses main_
  std::atomic<bool> want_connected_{false};
  std::atomic<std::uint64_t> link_losses_{0};
  std::uint16_t input_first_ = 0;  // the status block: all mapped input registers
  int input_count_ = 0;

  std::thread heartbeat_thread_;
  std::mutex heartbeat_mutex_;
  std::condition_variable heartbeat_cv_;
  bool heartbeat_run_ = false;
  std::uint16_t heartbeat_counter_ = 0;
  std::atomic<std::uint64_t> heartbeat_failures_{0};
  mutable std::mutex heartbeat_error_mutex_;
  std::string heartbeat_error_;
};

}  // namespace nf::hal::modbus
