#include "nf/bench/lab_link_pg.h"

#include <string>
#include <utility>

#include "nf/database/pg/background_publisher.h"
#include "nf/database/pg/conninfo.h"
#include "nf/database/pg/lab_store.h"

namespace nf::bench {
namespace {

class PgCampaignPublisher : public CampaignPublisher {
 public:
  PgCampaignPublisher(std::string db_path, std::string campaign_uuid, std::string conninfo)
      : db_path_(db_path),
        conninfo_(conninfo),
        publisher_(std::move(db_path), std::move(campaign_uuid), std::move(conninfo)) {}

  void trialStored() override { publisher_.trialStored(); }
  std::vector<std::string> takeNotices() override { return publisher_.takeNotices(); }

  Outcome finish(double wait_s, int finished_trials) override {
    const db::pg::BackgroundPublisher::Result r = publisher_.finish(wait_s);
    const db::pg::PublishSummary& p = r.published;
    Outcome out;
    out.all_published = r.last_ok;
    if (r.last_ok) {
      out.line = "published to lab store '" + db::pg::redactConninfo(conninfo_) + "': trials " +
                 std::to_string(p.trials_new) + " new, " + std::to_string(r.trials_in_store) + " of " +
                 std::to_string(finished_trials) + " finished there; events " + std::to_string(p.events_new) +
                 " new; Allan curves " + std::to_string(p.allan_curves_new) + " new (" + std::to_string(r.rounds) +
                 " rounds, " + std::to_string(r.failed_rounds) + " failed)";
    } else {
      out.line = "not all published: " + r.last_error + "; " + std::to_string(p.trials_new) +
                 " trial(s) reached it. The bench's file has everything: nfbench publish --db " + db_path_ + " --to '" +
                 db::pg::redactConninfo(conninfo_) + "'";
    }
    return out;
  }

 private:
  const std::string db_path_;
  const std::string conninfo_;
  db::pg::BackgroundPublisher publisher_;
};

class PgLabLink : public LabLink {
 public:
  bool isConnection(const std::string& text) const override { return db::pg::isLabConnection(text); }
  void requireNoPassword(const std::string& conninfo, const std::string& option) const override {
    db::pg::requireNoPassword(conninfo, option);
  }
  std::string redactPlanJson(const std::string& plan_json) const override { return db::pg::redactPlanJson(plan_json); }
  std::unique_ptr<CampaignPublisher> publisher(const std::string& db_path, const std::string& campaign_uuid,
                                               const std::string& conninfo) const override {
    return std::make_unique<PgCampaignPublisher>(db_path, campaign_uuid, conninfo);
  }
};

}  // namespace

std::shared_ptr<const LabLink> postgresLabLink() {
  return std::make_shared<const PgLabLink>();
}

}  // namespace nf::bench
