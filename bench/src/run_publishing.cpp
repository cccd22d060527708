// A run's background publishing to the plan's lab store (run_publishing.h).
#include "run_publishing.h"

#include "nf/database/pg/background_publisher.h"
#include "nf/database/pg/conninfo.h"

namespace nf::bench::run_detail {

RunPublishing::RunPublishing(const CampaignPlan& plan, const db::Store& store, db::RowId campaign_id, EventFn event,
                             LogFn log)
    : plan_(plan), store_(store), event_(std::move(event)), log_(std::move(log)) {
  if (plan_.publish_to.empty()) return;
  publisher_ = std::make_unique<db::pg::BackgroundPublisher>(store_.path(), store_.campaign(campaign_id)->uuid,
                                                             plan_.publish_to);
  publisher_->trialStored();  // the campaign row, and a resumed campaign's earlier trials
}

RunPublishing::~RunPublishing() = default;

void RunPublishing::trialStored() {
  if (publisher_) publisher_->trialStored();
}

void RunPublishing::notices() {
  if (!publisher_) return;
  for (const std::string& line : publisher_->takeNotices()) {
    event_("publish", line);
    log_(line);
  }
}

void RunPublishing::finish(double wait_s, RunSummary& summary) {
  if (!publisher_) return;
  const db::pg::BackgroundPublisher::Result r = publisher_->finish(wait_s);
  notices();
  publisher_.reset();
  const db::pg::PublishSummary& p = r.published;
  summary.published_all = r.last_ok;
  if (r.last_ok) {
    summary.publish_line = "published to lab store '" + db::pg::redactConninfo(plan_.publish_to) + "': trials " +
                           std::to_string(p.trials_new) + " new, " + std::to_string(r.trials_in_store) + " of " +
                           std::to_string(summary.finished_total) + " finished there; events " +
                           std::to_string(p.events_new) + " new; Allan curves " + std::to_string(p.allan_curves_new) +
                           " new (" + std::to_string(r.rounds) + " rounds, " + std::to_string(r.failed_rounds) +
                           " failed)";
  } else {
    summary.publish_line = "not all published: " + r.last_error + "; " + std::to_string(p.trials_new) +
                           " trial(s) reached it. The bench's file has everything: nfbench publish --db " +
                           store_.path() + " --to '" + db::pg::redactConninfo(plan_.publish_to) + "'";
  }
  event_("publish", summary.publish_line);
}

}  // namespace nf::bench::run_detail
