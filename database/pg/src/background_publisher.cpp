#include "nf/database/pg/background_publisher.h"

#include <chrono>
#include <regex>
#include <utility>

#include "nf/database/pg/conninfo.h"
#include "nf/database/store.h"

namespace nf::db::pg {
namespace {

// The same cause in round after round differs only in the trial or campaign it names: the uuids
// go, so a server down for a hundred trials is one line.
std::string causeOf(const std::string& message) {
  static const std::regex uuid("[0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12}");
  return std::regex_replace(message, uuid, "*");
}

}  // namespace

BackgroundPublisher::BackgroundPublisher(std::string db_path, std::string campaign_uuid, std::string conninfo,
                                         double network_timeout_s)
    : db_path_(std::move(db_path)),
      campaign_uuid_(std::move(campaign_uuid)),
      conninfo_(std::move(conninfo)),
      network_timeout_s_(network_timeout_s) {
  thread_ = std::thread([this] { loop(); });
}

BackgroundPublisher::~BackgroundPublisher() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    cancel_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void BackgroundPublisher::trialStored() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    pending_ = true;
  }
  wake_.notify_all();
}

std::vector<std::string> BackgroundPublisher::takeNotices() {
  const std::lock_guard<std::mutex> lock(mutex_);
  return std::exchange(notices_, {});
}

int BackgroundPublisher::roundsDone() {
  const std::lock_guard<std::mutex> lock(mutex_);
  return result_.rounds;
}

BackgroundPublisher::Result BackgroundPublisher::finish(double wait_s) {
  std::unique_lock<std::mutex> lock(mutex_);
  pending_ = true;
  wake_.notify_all();
  const bool done = idle_.wait_for(lock, std::chrono::duration<double>(wait_s), [this] { return !pending_ && !busy_; });
  if (!done) {
    result_.timed_out = true;
    cancel_ = true;
  }
  stop_ = true;
  wake_.notify_all();
  lock.unlock();
  if (thread_.joinable()) thread_.join();
  lock.lock();
  if (!done) {
    result_.last_ok = false;
    result_.last_error = "lab store '" + redactConninfo(conninfo_) + "': the last publish did not end within " +
                         std::to_string(static_cast<int>(wait_s)) + " s and was stopped between two trials";
  }
  return result_;
}

void BackgroundPublisher::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] { return pending_ || stop_; });
    if (cancel_ || !pending_) break;
    pending_ = false;
    busy_ = true;
    lock.unlock();
    round();
    lock.lock();
    busy_ = false;
    idle_.notify_all();
  }
  // finish() may be waiting for a round that will never run.
  pending_ = false;
  idle_.notify_all();
}

void BackgroundPublisher::round() {
  PublishSummary s;
  std::string error;
  try {
    OpenMode mode;
    mode.create_if_missing = false;
    mode.read_only = true;
    const Store local = Store::open(db_path_, mode);
    PublishOptions options;
    options.campaign_uuid = campaign_uuid_;
    options.network_timeout_s = network_timeout_s_;
    options.cancelled = [this] {
      const std::lock_guard<std::mutex> lock(mutex_);
      return cancel_;
    };
    s = publish(local, conninfo_, options);
  } catch (const std::exception& e) {
    error = e.what();
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  ++result_.rounds;
  if (!error.empty()) {
    ++result_.failed_rounds;
    result_.last_ok = false;
    result_.last_error = error;
    const std::string cause = causeOf(error);
    if (cause != reported_cause_) {
      notices_.push_back("publish failed: " + error + " (retried after the next trial; the bench's file has it all)");
      reported_cause_ = cause;
    }
    return;
  }
  PublishSummary& t = result_.published;
  t.campaigns_new += s.campaigns_new;
  t.campaigns_present = s.campaigns_present;
  t.trials_new += s.trials_new;
  t.trials_present = s.trials_present;
  t.events_new += s.events_new;
  t.allan_curves_new += s.allan_curves_new;
  t.noise_fits_new += s.noise_fits_new;
  t.raw_chunks_new += s.raw_chunks_new;
  t.bytes_sent += s.bytes_sent;
  result_.trials_in_store = s.trials_present + s.trials_new;
  result_.last_ok = !s.cancelled;
  if (s.cancelled)
    result_.last_error = "lab store '" + redactConninfo(conninfo_) + "': publish stopped between two trials";
  if (!reported_cause_.empty() && !s.cancelled) {
    notices_.push_back("publish: lab store '" + redactConninfo(conninfo_) + "' reachable again; " +
                       std::to_string(s.trials_new) + " trial(s) published");
    reported_cause_.clear();
  }
}

}  // namespace nf::db::pg
