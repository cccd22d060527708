#pragma once
// Publishing a campaign to the lab store while it runs (the plan's `publish_to`,
// docs/lab-store.md "Publishing while the campaign runs"). A bench never stops because the lab
// network is down: the publisher has its own thread and its own read-only connection to the
// bench's file, the runner's thread only sets a flag after each stored trial, and a failed round
// is retried after the next trial. Nothing here writes to the bench's file: the failures it
// collects are for the runner to store as events.
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "nf/database/pg/lab_store.h"

namespace nf::db::pg {

class BackgroundPublisher {
 public:
  /// What the rounds did, for the one line at the campaign's end.
  struct Result {
    int rounds = 0;            ///< publish rounds run (one per stored trial at most, and the last)
    int failed_rounds = 0;     ///< of those, the ones that failed
    bool last_ok = false;      ///< the last round ran and published everything there was
    bool timed_out = false;    ///< finish() gave up waiting for the last round
    PublishSummary published;  ///< summed over the rounds (campaigns_present/trials_present: the last round's)
    int trials_in_store = 0;   ///< the campaign's finished trials in the lab store after the last good round
    std::string last_error;    ///< the last failure's line, when !last_ok
  };

  /// Starts the thread. `db_path` is the bench's file (opened read-only per round), `campaign_uuid`
  /// the campaign to publish, `conninfo` the lab store (checked by requireNoPassword before).
  BackgroundPublisher(std::string db_path, std::string campaign_uuid, std::string conninfo,
                      double network_timeout_s = 10.0);
  /// Cancels a round under way (between two trials) and joins the thread.
  ~BackgroundPublisher();
  BackgroundPublisher(const BackgroundPublisher&) = delete;
  BackgroundPublisher& operator=(const BackgroundPublisher&) = delete;

  /// A trial has been stored: publish what is new. Never waits for a round (a flag under a mutex
  /// no round holds while it talks to the network or reads the file).
  void trialStored();
  /// Failure lines not handed out before, each distinct cause once (a server down for a hundred
  /// trials is one line), and "lab store reachable again" lines; for the runner's events table.
  std::vector<std::string> takeNotices();
  /// Rounds ended so far (a round is one publish, failed or not).
  int roundsDone();
  /// Runs a last round (the campaign's final status, events and Allan curves) and waits at most
  /// `wait_s` for it; then cancels what is still running between two trials and joins, which the
  /// network timeout bounds. Returns what all rounds did. Call once.
  Result finish(double wait_s);

 private:
  void loop();
  void round();

  const std::string db_path_;
  const std::string campaign_uuid_;
  const std::string conninfo_;
  const double network_timeout_s_;

  std::mutex mutex_;
  std::condition_variable wake_;  ///< work to do, or stop
  std::condition_variable idle_;  ///< a round ended
  bool pending_ = false;
  bool busy_ = false;
  bool stop_ = false;
  bool cancel_ = false;
  Result result_;
  std::string reported_cause_;  ///< the last cause handed out, so a repeat is not
  std::vector<std::string> notices_;
  std::thread thread_;
};

}  // namespace nf::db::pg
