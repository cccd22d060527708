// A run's background publishing to the plan's lab store (run_publishing.h).
#include "run_publishing.h"

#include <utility>

namespace nf::bench::run_detail {

RunPublishing::RunPublishing(const CampaignPlan& plan, const LabLink* lab, const db::Store& store,
                             db::RowId campaign_id, EventFn event, LogFn log)
    : event_(std::move(event)), log_(std::move(log)) {
  if (plan.publish_to.empty() || lab == nullptr) return;
  publisher_ = lab->publisher(store.path(), store.campaign(campaign_id)->uuid, plan.publish_to);
  publisher_->trialStored();  // the campaign row, and a resumed campaign's earlier trials
}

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
  const CampaignPublisher::Outcome r = publisher_->finish(wait_s, summary.finished_total);
  notices();
  publisher_.reset();
  summary.published_all = r.all_published;
  summary.publish_line = r.line;
  event_("publish", summary.publish_line);
}

}  // namespace nf::bench::run_detail
