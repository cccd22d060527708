// The simulated turntable server's answer to one request: the fault rules first, then the world's
// lockstep point and, with the lab's timing modelled, the round trip's legs (the encoder sampled
// when the request arrives), then the registers read or the command applied to the table.
#include <modbus.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "nf/core/units.h"
#include "nf/hal/modbus/modbus_error.h"
#include "nf/hal/modbus/sim_turntable_server.h"
#include "sim_server_detail.h"

namespace nf::hal::modbus {
namespace {

using nf::units::kDegPerRad;
using nf::units::kPi;
using sim_server::map;
using sim_server::mb;
constexpr double kFullTurnDeg = 360.0;
// How long a request waits for the world's lockstep point. The consumer's own requests find it at
// once (the world fills its window while the consumer waits for the reply); a request from another
// thread (a monitor, a GUI) may not, and is then served at the world's current time.
constexpr std::chrono::milliseconds kLockstepWaitLimit{250};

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

// The sizes of the request and of its reply as RTU frames (address, PDU, CRC): what a serial line
// carries, from the request as received (`off` is the transport's header before the PDU).
std::size_t rtuRequestBytes(int length, int off) {
  return static_cast<std::size_t>(std::max(0, length - off)) + 3;
}
std::size_t rtuResponseBytes(std::uint8_t function, int n) {
  // A read answers its registers (address, function, byte count, 2 per register, CRC); a write
  // echoes address, count or value (8 bytes in all).
  constexpr std::size_t kWriteReplyBytes = 8;
  if (function == function_code::kReadHoldingRegisters || function == function_code::kReadInputRegisters) {
    return 5 + 2 * static_cast<std::size_t>(std::max(0, n));
  }
  return kWriteReplyBytes;
}

}  // namespace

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
  std::optional<double> sampled_at;
  if (needsLockstepPoint(profile_, function, first, n, req, length, off)) {
    if (!world_.awaitLockstepPoint(kLockstepWaitLimit)) ++lockstep_misses_;
    if (world_.config().timing.enabled()) {
      double wall_delay_s = 0.0;
      sampled_at = world_.beginRequest(rtuRequestBytes(length, off), rtuResponseBytes(function, n), &wall_delay_s);
      // A paced world's round trip is real on the wall too (nfbench turntable latency times it).
      if (wall_delay_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(wall_delay_s));
    }
  }

  std::lock_guard<std::mutex> lock(mutex_);
  modbus_mapping_t* m = map(mapping_);
  switch (function) {
    case function_code::kReadHoldingRegisters:
      modbus_reply(ctx, req, length, m);
      return true;
    case function_code::kReadInputRegisters:
      refreshInputs(sampled_at);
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

void SimTurntableServer::refreshInputs(std::optional<double> sampled_at) {
  // Caller holds mutex_ (or is the constructor).
  const sim::TableState st = sampled_at ? world_.tableStateAt(*sampled_at) : world_.tableState();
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

}  // namespace nf::hal::modbus
