// One table under several units' trials (docs/bench.md "Several units"). Every unit's trial runs
// the same schedule on its own IMU's time, so each would send the same commands in the same order:
// the first unit to reach the m-th command sends it, the others take its outcome. In the
// simulation every unit's n-th status poll falls on the same sample too (one clock, the lockstep),
// so one request answers them all, bit for bit what a single-unit trial would have read; on real
// devices each unit polls at its own IMU's time, one request at a time.
#include "shared_table.h"

#include <atomic>
#include <exception>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <fmt/format.h>

namespace nf::bench::trial_detail {
namespace {

class SharedTable {
 public:
  SharedTable(hal::Turntable& table, bool share_polls, std::size_t units)
      : table_(table), share_polls_(share_polls), in_trial_(units), left_(units, false) {}

  enum class Kind { kMove, kRun, kStop, kHeartbeatOn, kHeartbeatOff, kClearFault, kHome, kAccel };

  void command(std::size_t& next, Kind kind, double value) {
    std::exception_ptr error;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      const std::size_t m = next++;
      if (m < commands_.size()) {
        const Command& c = commands_[m];
        if (c.kind != kind || c.value != value) {
          throw std::logic_error(fmt::format(
              "the units' trials disagree on the table's command {} (another unit sent a different one)", m + 1));
        }
        error = c.error;
      } else {
        Command c{kind, value, nullptr};
        try {
          send(kind, value);
          if (kind == Kind::kHeartbeatOn) heartbeat_on_ = true;
          if (kind == Kind::kHeartbeatOff) heartbeat_on_ = false;
        } catch (...) {
          c.error = std::current_exception();
        }
        commands_.push_back(c);
        error = c.error;
      }
    }
    if (error) std::rethrow_exception(error);
  }

  hal::TurntableStatus status(std::size_t& next) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!share_polls_) return table_.status();
    const std::size_t n = next++;
    if (n == polls_.size()) {
      Poll p;
      try {
        p.status = table_.status();
      } catch (...) {
        p.error = std::current_exception();
      }
      polls_.push_back(p);
    }
    const Poll& p = polls_[n];
    if (p.error) std::rethrow_exception(p.error);
    return p.status;
  }

  /// Unit `unit` has left the trial (`finished`: normally); the last one stops the table if none
  /// finished and switches the heartbeat off. Once per unit; later calls do nothing.
  void leave(std::size_t unit, bool finished) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (left_[unit]) return;
    left_[unit] = true;
    finished_ = finished_ || finished;
    if (--in_trial_ > 0) return;
    const auto attempt = [this](const char* what, const std::function<void()>& f) {
      try {
        f();
      } catch (const std::exception& e) {
        errors_.push_back(std::string("teardown: ") + what + " failed: " + e.what());
      }
    };
    if (!finished_) attempt("stop", [this] { table_.stop(); });
    if (heartbeat_on_) attempt("heartbeat off", [this] { table_.setHeartbeat(false); });
  }

  std::vector<std::string> errors() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return errors_;
  }
  hal::Turntable& table() { return table_; }

 private:
  void send(Kind kind, double value) {
    switch (kind) {
      case Kind::kMove:
        table_.moveTo(value);
        break;
      case Kind::kRun:
        table_.runAtRate(value);
        break;
      case Kind::kStop:
        table_.stop();
        break;
      case Kind::kHeartbeatOn:
        table_.setHeartbeat(true);
        break;
      case Kind::kHeartbeatOff:
        table_.setHeartbeat(false);
        break;
      case Kind::kClearFault:
        table_.clearFault();
        break;
      case Kind::kHome:
        table_.home();
        break;
      case Kind::kAccel:
        table_.setAccelLimit(value);
        break;
    }
  }

  struct Command {
    Kind kind;
    double value;
    std::exception_ptr error;
  };
  struct Poll {
    hal::TurntableStatus status;
    std::exception_ptr error;
  };
  hal::Turntable& table_;
  bool share_polls_;
  std::mutex mutex_;
  std::vector<Command> commands_;
  std::vector<Poll> polls_;
  std::size_t in_trial_;
  std::vector<bool> left_;
  bool finished_ = false;
  bool heartbeat_on_ = false;
  std::vector<std::string> errors_;
};

/// What one unit's trial sees of the shared table.
class UnitView final : public hal::Turntable {
 public:
  explicit UnitView(SharedTable& shared) : shared_(shared) {}
  void connect() override {}
  void disconnect() override {}
  bool isConnected() const override { return shared_.table().isConnected(); }
  void moveTo(double angle_rad) override { shared_.command(commands_, SharedTable::Kind::kMove, angle_rad); }
  void runAtRate(double rate_rad_s) override { shared_.command(commands_, SharedTable::Kind::kRun, rate_rad_s); }
  void stop() override { shared_.command(commands_, SharedTable::Kind::kStop, 0.0); }
  void emergencyStop() override { shared_.table().emergencyStop(); }  // any thread, at once
  void clearFault() override { shared_.command(commands_, SharedTable::Kind::kClearFault, 0.0); }
  void home() override { shared_.command(commands_, SharedTable::Kind::kHome, 0.0); }
  void setAccelLimit(double a) override { shared_.command(commands_, SharedTable::Kind::kAccel, a); }
  hal::TurntableStatus status() override { return shared_.status(polls_); }
  void setHeartbeat(bool on) override {
    shared_.command(commands_, on ? SharedTable::Kind::kHeartbeatOn : SharedTable::Kind::kHeartbeatOff, 0.0);
  }
  std::uint64_t linkLosses() const override { return shared_.table().linkLosses(); }
  std::string identity() const override { return shared_.table().identity(); }

 private:
  SharedTable& shared_;
  std::size_t commands_ = 0;
  std::size_t polls_ = 0;
};

}  // namespace

std::vector<TrialResult> runSharedTable(std::vector<UnitTrial>& units, hal::Turntable& table,
                                        const UnitsTrialOptions& options, const RunUnit& run) {
  SharedTable shared(table, options.share_polls, units.size());
  std::vector<std::unique_ptr<UnitView>> views;
  std::vector<TrialResult> results(units.size());
  for (std::size_t i = 0; i < units.size(); ++i) {
    views.push_back(std::make_unique<UnitView>(shared));
    units[i].control.leave = [&shared, i](bool finished) { shared.leave(i, finished); };
  }
  std::atomic<std::size_t> running{units.size()};
  const auto one = [&](std::size_t i) {
    UnitTrial& u = units[i];
    try {
      results[i] = run(u, *views[i]);
    } catch (const std::exception& e) {
      results[i].status = RunStatus::kFailed;
      results[i].cause =
          stopCause(FailureKind::kInternal, DeviceRole::kNone, std::string("internal error: ") + e.what());
    }
    results[i].unit = u.unit;
    shared.leave(i, false);  // in case the trial never got to its teardown
    try {
      if (options.unit_ended) options.unit_ended(results[i]);
    } catch (...) {
      // A display's trouble; the result stands.
    }
    try {
      if (options.unit_done) options.unit_done(u.unit);
    } catch (...) {
      // The unit's outcome is decided; its drain below keeps the others' world moving.
    }
    running.fetch_sub(1);
    // Keep reading this unit's IMU while others run: its bus (and, simulated, its emulator) must
    // not back up behind a reader that has stopped.
    est::ImuSample s;
    while (running.load() > 0) {
      try {
        if (u.imu->read(s, 0.05) == hal::ReadStatus::kEndOfStream) break;
      } catch (...) {
        break;
      }
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(units.size());
  for (std::size_t i = 1; i < units.size(); ++i) threads.emplace_back(one, i);
  if (!units.empty()) one(0);
  for (std::thread& t : threads) t.join();
  for (const std::string& e : shared.errors()) {
    if (units.empty()) break;
    ++results.front().teardown_failures;
    if (units.front().control.event) units.front().control.event("fault", e);
  }
  return results;
}

}  // namespace nf::bench::trial_detail
