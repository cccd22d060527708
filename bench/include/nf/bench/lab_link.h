#pragma once
// The lab store as the bench needs it (docs/lab-store.md): the checks of a plan's publish_to, the
// redaction of a stored plan, and a publisher of the running campaign. nf::bench defines this seam
// and links no database client, so reading a plan or running a campaign drags in no PostgreSQL;
// the programs wire in the PostgreSQL link (nf/bench/lab_link_pg.h, target nf::bench_lab) with
// setLabLink() before they read a plan. Without one, a plan with publish_to is refused.
#include <memory>
#include <string>
#include <vector>

namespace nf::bench {

/// Publishes one campaign while it runs, on a thread of its own (db::pg::BackgroundPublisher).
class CampaignPublisher {
 public:
  struct Outcome {
    bool all_published = false;  ///< the last round ended with everything in the lab store
    std::string line;            ///< what reached the lab store, or why not and how to send the rest
  };
  virtual ~CampaignPublisher() = default;
  /// A trial has been stored: publish what is new, without waiting.
  virtual void trialStored() = 0;
  /// Failure and recovery lines not handed out before, for the campaign's events.
  virtual std::vector<std::string> takeNotices() = 0;
  /// The last round, waited for at most `wait_s`; `finished_trials` is the campaign's count in the
  /// bench's file (the line says how many of them are in the lab store). Call once.
  virtual Outcome finish(double wait_s, int finished_trials) = 0;
};

class LabLink {
 public:
  virtual ~LabLink() = default;
  /// Whether `text` has the form of a connection string at all (a URI or keyword=value).
  virtual bool isConnection(const std::string& text) const = 0;
  /// Throws std::runtime_error "OPTION: why" for a string the client cannot read or that holds a
  /// password; the message never quotes the string.
  virtual void requireNoPassword(const std::string& conninfo, const std::string& option) const = 0;
  /// A plan's JSON text with its publish_to's secrets hidden, as a campaign row stores it.
  virtual std::string redactPlanJson(const std::string& plan_json) const = 0;
  /// Starts publishing campaign `campaign_uuid` of the bench's file `db_path` to `conninfo`.
  virtual std::unique_ptr<CampaignPublisher> publisher(const std::string& db_path, const std::string& campaign_uuid,
                                                       const std::string& conninfo) const = 0;
};

/// The program's link to the lab store; set once at start-up (nullptr: none).
void setLabLink(std::shared_ptr<const LabLink> link);
/// The link set by setLabLink, nullptr when the program has none.
const LabLink* labLink();

}  // namespace nf::bench
