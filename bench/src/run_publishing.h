#pragma once
// Private to bench/: a run's background publishing to the plan's lab store (docs/lab-store.md),
// through the program's LabLink. Its own thread and its own read-only connection, so the trials
// never wait for the lab; the run gets its notices as events and log lines, and at its end one
// line saying what reached the lab.
#include <functional>
#include <memory>
#include <string>

#include "nf/bench/campaign_runner.h"
#include "nf/bench/lab_link.h"
#include "nf/database/store.h"

namespace nf::bench::run_detail {

class RunPublishing {
 public:
  using EventFn = std::function<void(const std::string& kind, const std::string& message)>;
  using LogFn = std::function<void(const std::string&)>;
  /// Starts publishing through `lab` when the plan has publish_to (else every call does nothing;
  /// the runner has refused a plan with publish_to and no link): the campaign row, and a resumed
  /// campaign's earlier trials, at once.
  RunPublishing(const CampaignPlan& plan, const LabLink* lab, const db::Store& store, db::RowId campaign_id,
                EventFn event, LogFn log);
  RunPublishing(const RunPublishing&) = delete;
  RunPublishing& operator=(const RunPublishing&) = delete;

  void trialStored();
  /// The background publisher's failure (and recovery) lines: one event and one log line each.
  void notices();
  /// The last publish round (the campaign's final status, events and Allan curves), waiting up to
  /// `wait_s`, and the line saying what reached the lab store (summary.publish_line, also an event).
  void finish(double wait_s, RunSummary& summary);

 private:
  EventFn event_;
  LogFn log_;
  std::unique_ptr<CampaignPublisher> publisher_;
};

}  // namespace nf::bench::run_detail
