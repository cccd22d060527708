#include "nf/hal/modbus/modbus_turntable.h"

#include <modbus.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "nf/core/enum_names.h"
#include "nf/core/units.h"
#include "nf/hal/ignored_errors.h"
#include "nf/hal/modbus/modbus_error.h"

namespace nf::hal::modbus {
namespace {

using nf::units::kDegPerRad;
using nf::units::kTwoPi;

double wrapTwoPi(double a) {
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  return w >= kTwoPi ? 0.0 : w;
}

void setTimeout(modbus_t* ctx, std::chrono::milliseconds t) {
  const auto ms = static_cast<std::uint32_t>(std::max<std::int64_t>(t.count(), 1));
  modbus_set_response_timeout(ctx, ms / 1000, (ms % 1000) * 1000);
}

std::string describe(const char* fn, const std::string& what, std::uint16_t address, int count, int unit) {
  std::ostringstream s;
  s << "modbus: " << fn << " " << what << " (addr " << address;
  if (count > 1) s << "-" << (address + count - 1);
  s << ", unit " << unit << ")";
  return s.str();
}

}  // namespace

const char* exceptionName(std::uint8_t code) {
  namespace ec = exception_code;
  static constexpr EnumNames<std::uint8_t, 9> kNames = {
      {{ec::kIllegalFunction, "illegal function"},
       {ec::kIllegalDataAddress, "illegal data address"},
       {ec::kIllegalDataValue, "illegal data value"},
       {ec::kServerDeviceFailure, "server device failure"},
       {ec::kAcknowledge, "acknowledge"},
       {ec::kServerDeviceBusy, "server device busy"},
       {ec::kMemoryParityError, "memory parity error"},
       {ec::kGatewayPathUnavailable, "gateway path unavailable"},
       {ec::kGatewayTargetFailed, "gateway target device failed to respond"}}};
  static_assert(namesAreUnique(kNames));
  return nameOf(kNames, code, "unknown exception").data();
}

std::string functionName(std::uint8_t function) {
  namespace fc = function_code;
  static constexpr EnumNames<std::uint8_t, 4> kNames = {{{fc::kReadHoldingRegisters, "read holding registers"},
                                                         {fc::kReadInputRegisters, "read input registers"},
                                                         {fc::kWriteSingleRegister, "write single register"},
                                                         {fc::kWriteMultipleRegisters, "write multiple registers"}}};
  static_assert(namesAreUnique(kNames));
  const std::string_view name = nameOf(kNames, function, "");
  if (!name.empty()) return std::string(name);
  return fmt::format("function 0x{:02x}", function);
}

struct ModbusTurntable::Channel {
  modbus_t* ctx = nullptr;
  std::atomic<bool> connected{false};  // written under `mutex`, read by isConnected() without it
  bool opened_before = false;          // since connect(): a later open is a re-established link
  std::uint16_t transaction_id = 0;    // TCP: the last request's (tcpTransaction)
  std::mutex mutex;
  ~Channel() {
    if (ctx != nullptr) {
      modbus_close(ctx);
      modbus_free(ctx);
    }
  }
};

ModbusTurntable::ModbusTurntable(const std::string& url, RegisterProfile profile, ModbusTurntableOptions options)
    : ModbusTurntable(ModbusUrl::parse(url), std::move(profile), options) {}

ModbusTurntable::ModbusTurntable(const ModbusUrl& url, RegisterProfile profile, ModbusTurntableOptions options)
    : url_(url), profile_(std::move(profile)), options_(options), unit_id_(url.unit.value_or(profile_.unit_id)) {
  profile_.validate(profile_.name);
  const auto inputs = profile_.registers(RegisterTable::kInput);
  std::uint16_t lo = 0xFFFF;
  int hi = -1;
  for (const RegisterSpec* s : inputs) {
    lo = std::min(lo, s->address);
    hi = std::max(hi, int(s->lastAddress()));
  }
  input_first_ = lo;
  input_count_ = hi - lo + 1;
  if (input_count_ > MODBUS_MAX_READ_REGISTERS) {
    throw HalError(HalErrorKind::kConfig, "profile " + profile_.name + ": input registers span " +
                                              std::to_string(input_count_) + " addresses, more than one read (" +
                                              std::to_string(MODBUS_MAX_READ_REGISTERS) + ")");
  }
  auto make = [&]() {
    auto ch = std::make_unique<Channel>();
    if (url_.transport == ModbusUrl::Transport::kTcp) {
      ch->ctx = modbus_new_tcp_pi(url_.host.c_str(), std::to_string(url_.port).c_str());
    } else {
      ch->ctx = modbus_new_rtu(url_.device.c_str(), url_.baud, url_.parity, url_.data_bits, url_.stop_bits);
    }
    if (ch->ctx == nullptr) {
      throw HalError(HalErrorKind::kConfig,
                     "modbus: " + url_.toString() + ": cannot create a context: " + modbus_strerror(errno));
    }
    modbus_set_slave(ch->ctx, unit_id_);
    return ch;
  };
  main_ = make();
  if (url_.transport == ModbusUrl::Transport::kTcp) aux_ = make();
}

ModbusTurntable::~ModbusTurntable() {
  try {
    disconnect();
  } catch (const std::exception&) {
    // A destructor cannot report; the device's watchdog is the backstop for a failed stop.
  }
}

ModbusTurntable::Channel& ModbusTurntable::auxChannel() {
  return aux_ ? *aux_ : *main_;
}

void ModbusTurntable::openChannel(Channel& ch) {
  // libmodbus's TCP connect waits for the response timeout, so it doubles as connect timeout.
  setTimeout(ch.ctx, options_.connect_timeout);
  const int rc = modbus_connect(ch.ctx);
  const int err = errno;
  setTimeout(ch.ctx, options_.response_timeout);
  if (rc == -1) {
    modbus_close(ch.ctx);
    errno = err;
    throw HalError(HalErrorKind::kConnection, std::string(modbus_strerror(err)));
  }
  // No byte timeout: then libmodbus's response timeout governs the whole reply, not only its first
  // byte (modbus_set_byte_timeout(3): "the full confirmation response must be received before
  // expiration of the response timeout"; Linux's select() counts the time down). With a byte
  // timeout, a device sending a byte every 0.9 s held a 1 s status read for 30 s.
  modbus_set_byte_timeout(ch.ctx, 0, 0);
  ch.connected = true;
  if (ch.opened_before && &ch == main_.get()) ++link_losses_;
  ch.opened_before = true;
}

void ModbusTurntable::closeChannel(Channel& ch) {
  if (ch.connected) modbus_close(ch.ctx);
  ch.connected = false;
}

void ModbusTurntable::ensureConnected(Channel& ch, bool force) {
  if (!want_connected_ && !force) {
    throw ModbusError(HalErrorKind::kConnection, "modbus: " + url_.toString() + ": not connected (call connect())", 0,
                      "", 0, unit_id_);
  }
  if (ch.connected && url_.transport == ModbusUrl::Transport::kTcp) {
    // A peer that closed the connection shows as EOF before we send anything: reconnecting now is
    // not a retry (nothing went out), and spares the caller a needless kConnection.
    char byte = 0;
    const ssize_t n = recv(modbus_get_socket(ch.ctx), &byte, 1, MSG_PEEK | MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) closeChannel(ch);
    // n > 0: stray bytes of a late reply; flush them so they are not taken for the next answer.
    if (n > 0) modbus_flush(ch.ctx);
  }
  if (ch.connected) return;
  auto backoff = options_.reconnect_initial_backoff;
  std::string last;
  const int attempts = std::max(1, options_.reconnect_attempts);
  for (int i = 0; i < attempts; ++i) {
    try {
      openChannel(ch);
      return;
    } catch (const HalError& e) {
      last = e.what();
    }
    if (i + 1 < attempts) {
      std::this_thread::sleep_for(backoff);
      backoff = std::min(backoff * 2, options_.reconnect_max_backoff);
    }
  }
  throw ModbusError(
      HalErrorKind::kConnection,
      "modbus: connect " + url_.toString() + " failed after " + std::to_string(attempts) + " attempt(s): " + last, 0,
      "", 0, unit_id_);
}

void ModbusTurntable::throwTransactionError(Channel& ch, int err, std::uint8_t function, const std::string& what,
                                            const std::string& register_name, std::uint16_t address) {
  if (err > MODBUS_ENOBASE && err <= EMBXGTAR) {
    const auto code = static_cast<std::uint8_t>(err - MODBUS_ENOBASE);
    throw ModbusError(HalErrorKind::kDeviceException,
                      what + ": exception " + std::to_string(code) + " " + exceptionName(code), function, register_name,
                      address, unit_id_, code);
  }
  // Anything but an exception response leaves the link in an unknown state (a late reply would
  // be read as the answer to the next request): close it, the next call reconnects.
  closeChannel(ch);
  if (err == ETIMEDOUT) {
    throw ModbusError(HalErrorKind::kTimeout,
                      what + ": no reply within " + std::to_string(options_.response_timeout.count()) + " ms", function,
                      register_name, address, unit_id_);
  }
  if (err >= EMBBADCRC && err <= EMBBADSLAVE) {
    throw ModbusError(HalErrorKind::kProtocol, what + ": bad reply: " + modbus_strerror(err), function, register_name,
                      address, unit_id_);
  }
  throw ModbusError(HalErrorKind::kConnection, what + ": " + modbus_strerror(err), function, register_name, address,
                    unit_id_);
}

std::vector<std::uint8_t> ModbusTurntable::tcpTransaction(Channel& ch, std::uint8_t function,
                                                          const std::vector<std::uint8_t>& data,
                                                          const std::string& what, const std::string& register_name,
                                                          std::uint16_t address) {
  // MBAP header (Modbus Messaging on TCP/IP Implementation Guide v1.0b §3.1.3): transaction id,
  // protocol id 0, length of what follows (unit id, function code, data), unit id.
  ch.transaction_id = static_cast<std::uint16_t>(ch.transaction_id + 1);
  const std::uint16_t tid = ch.transaction_id;
  const auto length = static_cast<std::uint16_t>(data.size() + 2);
  std::vector<std::uint8_t> req = {static_cast<std::uint8_t>(tid >> 8),
                                   static_cast<std::uint8_t>(tid & 0xFF),
                                   0,
                                   0,
                                   static_cast<std::uint8_t>(length >> 8),
                                   static_cast<std::uint8_t>(length & 0xFF),
                                   static_cast<std::uint8_t>(unit_id_),
                                   function};
  req.insert(req.end(), data.begin(), data.end());
  const int fd = modbus_get_socket(ch.ctx);
  for (std::size_t off = 0; off < req.size();) {
    const ssize_t n = ::send(fd, req.data() + off, req.size() - off, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      throwTransactionError(ch, errno, function, what, register_name, address);
    }
    off += static_cast<std::size_t>(n);
  }
  // libmodbus frames the reply (by its function code and byte count) within the response timeout;
  // the checks are ours.
  std::uint8_t rsp[MODBUS_TCP_MAX_ADU_LENGTH];
  const int rc = modbus_receive_confirmation(ch.ctx, rsp);
  if (rc == -1) throwTransactionError(ch, errno, function, what, register_name, address);
  auto refuse = [&](const std::string& why) {
    closeChannel(ch);  // a reply to something else: what follows on the link cannot be trusted
    throw ModbusError(HalErrorKind::kProtocol, what + ": bad reply: " + why, function, register_name, address,
                      unit_id_);
  };
  if (rc < 9) refuse(std::to_string(rc) + " bytes");
  const auto word = [&rsp](int i) { return static_cast<std::uint16_t>((rsp[i] << 8) | rsp[i + 1]); };
  if (word(0) != tid) refuse(fmt::format("transaction id {}, expected {}", word(0), tid));
  if (word(2) != 0) refuse(fmt::format("protocol id {}, expected 0 (Modbus)", word(2)));
  if (word(4) != rc - 6) refuse(fmt::format("length field {}, but {} bytes follow it", word(4), rc - 6));
  if (rsp[6] != unit_id_) refuse(fmt::format("unit id {}, expected {}", rsp[6], unit_id_));
  if (rsp[7] == (function | 0x80)) {
    const std::uint8_t code = rsp[8];
    if (code >= exception_code::kIllegalFunction && code <= exception_code::kGatewayTargetFailed) {
      throwTransactionError(ch, MODBUS_ENOBASE + code, function, what, register_name, address);
    }
    refuse(fmt::format("exception code {} (not a Modbus exception)", code));
  }
  if (rsp[7] != function) refuse("function code " + functionName(rsp[7]) + ", expected " + functionName(function));
  return std::vector<std::uint8_t>(rsp + 8, rsp + rc);
}

void ModbusTurntable::readBlock(Channel& ch, RegisterTable table, std::uint16_t first, int count, std::uint16_t* dst,
                                const std::string& what) {
  const bool input = table == RegisterTable::kInput;
  const std::uint8_t function = input ? function_code::kReadInputRegisters : function_code::kReadHoldingRegisters;
  const std::string label = describe(functionName(function).c_str(), what, first, count, unit_id_);
  const std::string bare =
      what.size() >= 2 && what.front() == '\'' && what.back() == '\'' ? what.substr(1, what.size() - 2) : what;
  if (url_.transport == ModbusUrl::Transport::kTcp) {
    const std::vector<std::uint8_t> reply =
        tcpTransaction(ch, function,
                       {static_cast<std::uint8_t>(first >> 8), static_cast<std::uint8_t>(first & 0xFF),
                        static_cast<std::uint8_t>(count >> 8), static_cast<std::uint8_t>(count & 0xFF)},
                       label, bare, first);
    const auto bytes = static_cast<std::size_t>(count) * 2;
    if (reply.size() != 1 + bytes || reply[0] != bytes) {
      closeChannel(ch);
      throw ModbusError(
          HalErrorKind::kProtocol,
          label + ": bad reply: " + std::to_string(reply.empty() ? 0 : reply[0] / 2) + " registers in the reply",
          function, bare, first, unit_id_);
    }
    for (int i = 0; i < count; ++i) dst[i] = static_cast<std::uint16_t>((reply[1 + 2 * i] << 8) | reply[2 + 2 * i]);
    return;
  }
  const int rc =
      input ? modbus_read_input_registers(ch.ctx, first, count, dst) : modbus_read_registers(ch.ctx, first, count, dst);
  if (rc == -1) throwTransactionError(ch, errno, function, label, bare, first);
  if (rc != count) {
    throw ModbusError(HalErrorKind::kProtocol, label + ": " + std::to_string(rc) + " registers in the reply", function,
                      what, first, unit_id_);
  }
}

void ModbusTurntable::writeRegister(Channel& ch, const RegisterSpec& spec, double value) {
  std::uint16_t words[2] = {0, 0};
  encode(spec, profile_.word_order, value, words);  // kConfig before anything is sent
  const bool single = spec.count() == 1;
  const std::uint8_t function = single ? function_code::kWriteSingleRegister : function_code::kWriteMultipleRegisters;
  const std::string label =
      describe(functionName(function).c_str(), "'" + spec.name + "'", spec.address, spec.count(), unit_id_);
  if (url_.transport == ModbusUrl::Transport::kTcp) {
    // The reply echoes the address and the value (function 6) or the count (function 16): MODBUS
    // Application Protocol v1.1b3 §6.6 and §6.12.
    std::vector<std::uint8_t> data = {static_cast<std::uint8_t>(spec.address >> 8),
                                      static_cast<std::uint8_t>(spec.address & 0xFF)};
    if (single) {
      data.push_back(static_cast<std::uint8_t>(words[0] >> 8));
      data.push_back(static_cast<std::uint8_t>(words[0] & 0xFF));
    } else {
      data.push_back(0);
      data.push_back(static_cast<std::uint8_t>(spec.count()));
      data.push_back(static_cast<std::uint8_t>(2 * spec.count()));
      for (int i = 0; i < spec.count(); ++i) {
        data.push_back(static_cast<std::uint8_t>(words[i] >> 8));
        data.push_back(static_cast<std::uint8_t>(words[i] & 0xFF));
      }
    }
    const std::vector<std::uint8_t> reply = tcpTransaction(ch, function, data, label, spec.name, spec.address);
    if (reply.size() != 4 || !std::equal(reply.begin(), reply.end(), data.begin())) {
      closeChannel(ch);
      throw ModbusError(HalErrorKind::kProtocol, label + ": bad reply: the echo does not match the request", function,
                        spec.name, spec.address, unit_id_);
    }
    return;
  }
  const int rc = single ? modbus_write_register(ch.ctx, spec.address, words[0])
                        : modbus_write_registers(ch.ctx, spec.address, spec.count(), words);
  if (rc == -1) throwTransactionError(ch, errno, function, label, spec.name, spec.address);
}

void ModbusTurntable::command(Channel& ch, TurntableCommand cmd) {
  try {
    writeRegister(ch, profile_.command, static_cast<double>(cmd));
  } catch (const ModbusError& e) {
    if (e.kind() != HalErrorKind::kDeviceException) throw;
    // A refused command usually means a latched fault; say which, so the operator knows to clear it.
    std::uint16_t words[2] = {0, 0};
    try {
      readBlock(ch, RegisterTable::kInput, profile_.status.address, 1, words, "'status'");
      const auto flags = words[0];
      readBlock(ch, RegisterTable::kInput, profile_.fault_code.address, 1, words, "'fault_code'");
      const auto fault = static_cast<TurntableFault>(words[0]);
      if ((flags & (status_bit::kFault | status_bit::kEstop)) != 0) {
        throw ModbusError(
            HalErrorKind::kDeviceFault,
            std::string(e.what()) + ": refused while fault '" + toString(fault) + "' is latched (clear it first)",
            e.function(), e.registerName(), e.address(), e.unitId(), e.exceptionCode(), fault);
      }
    } catch (const ModbusError& inner) {
      if (inner.kind() == HalErrorKind::kDeviceFault) throw;
    }
    throw;
  }
}

void ModbusTurntable::connect() {
  want_connected_ = true;
  std::lock_guard<std::mutex> lock(main_->mutex);
  ensureConnected(*main_);
  if (aux_) {
    // The e-stop path is opened now so that an e-stop does not pay a connect first; if it fails the
    // e-stop connects on demand.
    std::lock_guard<std::mutex> aux_lock(aux_->mutex);
    try {
      ensureConnected(*aux_);
    } catch (const HalError& e) {
      noteIgnoredError("modbus: e-stop channel connect (retried on demand)", e.what());
    }
  }
}

void ModbusTurntable::disconnect() {
  std::string failure;
  if (want_connected_ && options_.stop_on_close) {
    // Also when the link broke since (after a timeout, say): a table left spinning is a hazard,
    // worth one reconnect.
    std::lock_guard<std::mutex> lock(main_->mutex);
    try {
      ensureConnected(*main_);
      command(*main_, TurntableCommand::kStop);
    } catch (const HalError& e) {
      failure = e.what();
    }
  }
  try {
    setHeartbeat(false);
  } catch (const HalError& e) {
    // A watchdog left armed trips once the heartbeat has stopped and stops the table: the safe
    // side, so the disconnect goes on.
    noteIgnoredError("modbus: heartbeat off on disconnect", e.what());
  }
  want_connected_ = false;
  {
    std::lock_guard<std::mutex> lock(main_->mutex);
    closeChannel(*main_);
    main_->opened_before = false;  // a deliberate disconnect is not a lost link
  }
  if (aux_) {
    std::lock_guard<std::mutex> lock(aux_->mutex);
    closeChannel(*aux_);
  }
  if (!failure.empty()) throw HalError(HalErrorKind::kConnection, "disconnect: stop not confirmed: " + failure);
}

bool ModbusTurntable::isConnected() const {
  return want_connected_ && main_->connected;
}

void ModbusTurntable::moveTo(double angle_rad) {
  if (!(angle_rad >= 0.0 && angle_rad < kTwoPi)) {
    throw HalError(HalErrorKind::kConfig, "moveTo: angle " + std::to_string(angle_rad) + " rad is outside [0, 2pi)");
  }
  double deg = angle_rad * kDegPerRad;
  // Angles just under a full turn may round to 360 in the register (float32 keeps 24 bits, a
  // scaled integer rounds to its step), which a table refuses: 360 is the direction of 0.
  std::uint16_t words[2] = {0, 0};
  encode(profile_.target_position_deg, profile_.word_order, deg, words);
  if (decode(profile_.target_position_deg, profile_.word_order, words) >= 360.0) deg = 0.0;
  std::lock_guard<std::mutex> lock(main_->mutex);
  ensureConnected(*main_);
  writeRegister(*main_, profile_.target_position_deg, deg);
  command(*main_, TurntableCommand::kMove);
}

void ModbusTurntable::runAtRate(double rate_rad_s) {
  if (!std::isfinite(rate_rad_s)) throw HalError(HalErrorKind::kConfig, "runAtRate: rate is not finite");
  std::lock_guard<std::mutex> lock(main_->mutex);
  ensureConnected(*main_);
  writeRegister(*main_, profile_.target_rate_deg_s, rate_rad_s * kDegPerRad);
  command(*main_, TurntableCommand::kRun);
}

void ModbusTurntable::stop() {
  std::lock_guard<std::mutex> lock(main_->mutex);
  ensureConnected(*main_);
  command(*main_, TurntableCommand::kStop);
}

void ModbusTurntable::home() {
  std::lock_guard<std::mutex> lock(main_->mutex);
  ensureConnected(*main_);
  command(*main_, TurntableCommand::kHome);
}

void ModbusTurntable::emergencyStop() {
  Channel& ch = auxChannel();
  std::lock_guard<std::mutex> lock(ch.mutex);
  ensureConnected(ch, true);
  try {
    command(ch, TurntableCommand::kEmergencyStop);
  } catch (const ModbusError& e) {
    if (e.kind() != HalErrorKind::kConnection) throw;
    // The one deliberate re-send in this driver: e-stop is idempotent and must arrive, and a
    // connection error here means the link broke (the socket was already dead), so send it once
    // more on a fresh connection.
    ensureConnected(ch, true);
    command(ch, TurntableCommand::kEmergencyStop);
  }
}

void ModbusTurntable::clearFault() {
  std::lock_guard<std::mutex> lock(main_->mutex);
  ensureConnected(*main_);
  command(*main_, TurntableCommand::kClearFault);
}

void ModbusTurntable::setAccelLimit(double accel_rad_s2) {
  if (!(accel_rad_s2 > 0.0 && std::isfinite(accel_rad_s2))) {
    throw HalError(HalErrorKind::kConfig, "setAccelLimit: " + std::to_string(accel_rad_s2) + " rad/s^2 is not > 0");
  }
  std::lock_guard<std::mutex> lock(main_->mutex);
  ensureConnected(*main_);
  writeRegister(*main_, profile_.accel_limit_deg_s2, accel_rad_s2 * kDegPerRad);
}

TurntableStatus ModbusTurntable::status() {
  std::vector<std::uint16_t> words(static_cast<std::size_t>(input_count_));
  const auto inputs = profile_.registers(RegisterTable::kInput);
  std::string label = "'" + inputs.front()->name + "'..'" + inputs.back()->name + "'";
  {
    std::lock_guard<std::mutex> lock(main_->mutex);
    ensureConnected(*main_);
    try {
      readBlock(*main_, RegisterTable::kInput, input_first_, input_count_, words.data(), label);
    } catch (const ModbusError& e) {
      if (e.kind() == HalErrorKind::kConnection && options_.read_reconnects) {
        ensureConnected(*main_);
        readBlock(*main_, RegisterTable::kInput, input_first_, input_count_, words.data(), label);
      } else if (e.kind() == HalErrorKind::kDeviceException) {
        // Name the register the device refuses: reads are idempotent, so ask one at a time.
        for (const RegisterSpec* s : inputs) {
          std::uint16_t one[2] = {0, 0};
          readBlock(*main_, RegisterTable::kInput, s->address, s->count(), one, "'" + s->name + "'");
        }
        throw;
      } else {
        throw;
      }
    }
  }
  auto at = [&](const RegisterSpec& s) { return decode(s, profile_.word_order, &words[s.address - input_first_]); };
  TurntableStatus st;
  st.position = wrapTwoPi(at(profile_.position_deg) / kDegPerRad);
  st.rate = at(profile_.rate_deg_s) / kDegPerRad;
  st.flags = static_cast<std::uint16_t>(at(profile_.status));
  st.fault = static_cast<TurntableFault>(static_cast<std::uint16_t>(at(profile_.fault_code)));
  st.encoder_counts = static_cast<std::uint32_t>(at(profile_.encoder_counts));
  st.command_ack = static_cast<std::uint16_t>(at(profile_.command_ack));
  if (profile_.latched_position_deg && profile_.latched_sync_counter) {
    SyncLatch latch;
    latch.position = wrapTwoPi(at(*profile_.latched_position_deg) / kDegPerRad);
    latch.sync_counter = static_cast<std::uint32_t>(at(*profile_.latched_sync_counter));
    st.latch = latch;
  }
  return st;
}

void ModbusTurntable::setHeartbeat(bool enabled) {
  if (enabled) {
    {
      std::lock_guard<std::mutex> lock(heartbeat_mutex_);
      if (heartbeat_run_) return;
    }
    {
      std::lock_guard<std::mutex> lock(main_->mutex);
      ensureConnected(*main_);
      writeRegister(*main_, profile_.watchdog_timeout, profile_.watchdog_timeout_ms);
    }
    std::lock_guard<std::mutex> lock(heartbeat_mutex_);
    heartbeat_run_ = true;
    heartbeat_thread_ = std::thread([this] { heartbeatLoop(); });
    return;
  }
  const bool was_running = heartbeat_thread_.joinable();
  stopHeartbeatThread();
  if (was_running) {
    std::lock_guard<std::mutex> lock(main_->mutex);
    if (main_->connected) {
      ensureConnected(*main_);
      writeRegister(*main_, profile_.watchdog_timeout, 0.0);
    }
  }
}

void ModbusTurntable::stopHeartbeatThread() {
  {
    std::lock_guard<std::mutex> lock(heartbeat_mutex_);
    heartbeat_run_ = false;
  }
  heartbeat_cv_.notify_all();
  if (heartbeat_thread_.joinable()) heartbeat_thread_.join();
}

void ModbusTurntable::heartbeatLoop() {
  const auto period = std::chrono::milliseconds(std::max<int>(1, profile_.heartbeat_period_ms));
  std::unique_lock<std::mutex> lock(heartbeat_mutex_);
  while (heartbeat_run_) {
    lock.unlock();
    try {
      Channel& ch = auxChannel();
      std::lock_guard<std::mutex> bus(ch.mutex);
      ensureConnected(ch);
      heartbeat_counter_ = static_cast<std::uint16_t>(heartbeat_counter_ + 1);
      writeRegister(ch, profile_.watchdog_counter, heartbeat_counter_);
    } catch (const std::exception& e) {
      ++heartbeat_failures_;
      std::lock_guard<std::mutex> err(heartbeat_error_mutex_);
      heartbeat_error_ = e.what();
    }
    lock.lock();
    heartbeat_cv_.wait_for(lock, period, [this] { return !heartbeat_run_; });
  }
}

std::string ModbusTurntable::lastHeartbeatError() const {
  std::lock_guard<std::mutex> lock(heartbeat_error_mutex_);
  return heartbeat_error_;
}

std::string ModbusTurntable::identity() const {
  return "modbus " + url_.toString() + " unit " + std::to_string(unit_id_) + " profile " + profile_.name;
}

}  // namespace nf::hal::modbus
