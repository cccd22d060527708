#pragma once
// The lab store: one PostgreSQL database where every bench publishes its SQLite campaigns, and
// reports read across benches and units (docs/lab-store.md).
//
// Contract:
// - Connections take a libpq URI or conninfo string. A password inside it is refused before any
//   connection is tried: credentials come from libpq's own places (PGPASSFILE / ~/.pgpass, a
//   service file, PGPASSWORD), so no plan, database row, log or error message ever holds one.
// - The PostgreSQL schema is versioned (table schema_version) and migrated forward in one
//   transaction under an advisory lock; a newer schema than this build's is refused.
// - publish() reads the bench's file read-only and copies what is not in the lab store yet. Each
//   campaign row, each trial (with its series, raw chunks and bus log) and each campaign's events,
//   Allan curves and noise fits is one transaction, keyed on the global ids (UUIDs) with INSERT …
//   ON CONFLICT DO NOTHING: a publish killed at any point and run again leaves every row exactly
//   once. A reprocessed trial is a new row linked to its original; no result is ever overwritten.
// - All SQL is prepared statements with bound parameters.
// - Every failure is a LabError with one line naming the store (its connection string, through
//   redactConninfo) and what failed.
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/database/pg/conninfo.h"
#include "nf/database/result_source.h"
#include "nf/database/store.h"

namespace nf::db::pg {

/// The version of the lab store's schema this build writes (table schema_version).
inline constexpr int kLabSchemaVersion = 3;

class LabError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Refuses (LabError naming `option`) a connection string that holds a password (user:password@,
/// password, sslpassword; holdsSecret() in conninfo.h), or one libpq cannot parse. The message never
/// quotes the string; libpq's reason for a refusal is left out when the string holds a secret.
void requireNoPassword(const std::string& conninfo, const std::string& option);

/// Creates the schema or migrates it to kLabSchemaVersion; returns the version found before.
/// The first migration creates the group roles nfbench_bench and nfbench_report, so it needs a
/// role with CREATEROLE (the lab's administrator). network_timeout_s > 0 bounds the connect and
/// every wait on the network to about that long (libpq's connect_timeout, tcp_user_timeout and
/// keepalives, where the connection string sets none).
int migrate(const std::string& conninfo, double network_timeout_s = 0.0);

struct PublishOptions {
  bool raw = false;  ///< also copy the raw IMU recordings and bus logs
  /// Called after each trial with a line of progress (nothing when empty).
  std::function<void(const std::string&)> progress;
  /// Called as each finished trial is taken up (published, or found there): the campaign's
  /// position among the selected ones (0-based) and their count, the trial's position (1-based)
  /// and the campaign's finished trials. For a progress bar.
  std::function<void(int campaign, int campaigns, std::size_t trial, std::size_t trials)> step;
  /// Asked before each campaign and each trial; true stops the publish there (what committed
  /// stays, the summary says `cancelled`). Each trial is one transaction, so stopping between two
  /// leaves nothing half-published.
  std::function<bool()> cancelled;
  /// Only this campaign of the file (its uuid); empty: every campaign.
  std::string campaign_uuid;
  /// As migrate()'s: > 0 bounds every wait on the network (the background publisher's 10 s).
  double network_timeout_s = 0.0;
};

struct PublishSummary {
  int campaigns_new = 0;
  int campaigns_present = 0;
  int trials_new = 0;
  int trials_present = 0;
  int events_new = 0;
  int allan_curves_new = 0;
  int noise_fits_new = 0;
  int raw_chunks_new = 0;
  std::size_t bytes_sent = 0;  ///< raw chunk and bus-log bytes of the new trials
  int skipped_unowned = 0;     ///< Allan curves / noise fits of no campaign: not published
  bool cancelled = false;      ///< PublishOptions::cancelled stopped it before the end
};

/// "campaigns 1 new, 2 already there; trials 120 new, …; noise fits 0 new[; raw chunks N new (B
/// bytes)]": what `nfbench publish` and the desktop app's Publish say.
std::string describe(const PublishSummary& summary, bool raw);

/// Copies `local` to the lab store at `conninfo` (migrating its schema first when allowed).
PublishSummary publish(const Store& local, const std::string& conninfo, const PublishOptions& options = {});

/// The lab store read as a report source; ids are the lab store's own.
class LabReader : public ResultSource {
 public:
  /// Connects and checks the schema version (LabError when absent or newer than this build's).
  /// network_timeout_s as migrate()'s (the desktop app waits 10 s at most, not the TCP default).
  static std::unique_ptr<LabReader> open(const std::string& conninfo, double network_timeout_s = 0.0);
  ~LabReader() override;
  LabReader(const LabReader&) = delete;
  LabReader& operator=(const LabReader&) = delete;

  std::string label() const override;
  std::optional<RowId> latestCampaignId() const override;
  std::optional<CampaignRecord> campaign(RowId campaign_id) const override;
  std::vector<CampaignRecord> campaigns() const override;
  std::vector<TrialRow> trials(RowId campaign_id) const override;
  using ResultSource::finishedTrials;
  std::vector<FinishedTrial> finishedTrials(RowId campaign_id, bool include_derived) const override;
  std::vector<StoredEvent> events(RowId campaign_id) const override;
  std::vector<AllanCurveRecord> allanCurves(std::optional<RowId> campaign_id) const override;
  std::vector<NoiseFitRecord> noiseFits(std::optional<RowId> campaign_id) const override;
  /// A finished trial's 1 Hz series (as Store::trialSeries), by its lab id.
  std::vector<SeriesRow> trialSeries(RowId trial_id) const;

  struct Impl;

 private:
  explicit LabReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace nf::db::pg
