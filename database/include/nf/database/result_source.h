#pragma once
// What a report reads from a store (docs/lab-store.md): the bench's SQLite file (db::Store) and the
// lab's PostgreSQL store (db::pg::LabReader) both give it, so the report code runs on either.
// Row ids are the store's own: a campaign's id in the lab store is not its id in the bench's file;
// its uuid is the same in both.
#include <optional>
#include <string>
#include <vector>

#include "nf/database/records.h"

namespace nf::db {

class ResultSource {
 public:
  virtual ~ResultSource() = default;

  /// The store as error messages name it: the file's path, or the lab store's URI (which never
  /// holds a password).
  virtual std::string label() const = 0;
  /// The campaign a report shows when none is named: the last one created.
  virtual std::optional<RowId> latestCampaignId() const = 0;
  virtual std::optional<CampaignRecord> campaign(RowId campaign_id) const = 0;
  /// Every campaign, devices filled: oldest first.
  virtual std::vector<CampaignRecord> campaigns() const = 0;
  /// The plan trials (not derived rows), plan order.
  virtual std::vector<TrialRow> trials(RowId campaign_id) const = 0;
  /// Finished trials with their results, plan order (derived rows after their original when
  /// include_derived).
  virtual std::vector<FinishedTrial> finishedTrials(RowId campaign_id, bool include_derived) const = 0;
  std::vector<FinishedTrial> finishedTrials(RowId campaign_id) const { return finishedTrials(campaign_id, false); }
  virtual std::vector<StoredEvent> events(RowId campaign_id) const = 0;
  /// A campaign's curves, or every curve (nullopt).
  virtual std::vector<AllanCurveRecord> allanCurves(std::optional<RowId> campaign_id) const = 0;
  virtual std::vector<NoiseFitRecord> noiseFits(std::optional<RowId> campaign_id) const = 0;

 protected:
  ResultSource() = default;
  ResultSource(const ResultSource&) = default;
  ResultSource(ResultSource&&) = default;
  ResultSource& operator=(const ResultSource&) = default;
  ResultSource& operator=(ResultSource&&) = default;
};

}  // namespace nf::db
