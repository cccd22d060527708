#pragma once
// The nfbench SQLite store: one file per lab bench (docs/database.md).
//
// Contract:
// - Store::open() refuses, with a one-line StoreError naming the file and before anything is
//   written, a file that is not SQLite, an SQLite file of another application, a schema newer than
//   this build, and a read-only file or directory when writing is needed. An older schema opened
//   writable is migrated forward in one transaction; opened read-only, it is read through a private
//   copy migrated in the same way, and the file itself is only read (readsMigratedCopy).
// - Every write method is one transaction: it commits completely or leaves nothing. finishTrial()
//   writes the result row, the 1 Hz series, the raw IMU chunks, the bus log and the events together,
//   so after a crash a trial is either finished with all its data or still not finished.
// - All SQL is constant text with bound parameters.
// - Before anything else is read, open() checks the file's schema objects (tables, indexes,
//   triggers, views) against exactly those nfbench creates for its schema version, and refuses an
//   extra or altered one by name: a file from someone else cannot run its own SQL. Every
//   connection is opened in defensive mode with trusted_schema off, with URI filenames off (the
//   path checked is the path opened), and with a progress handler that stops a statement beyond
//   its time budget or after a stop signal (setStopFlag).
// - A Store is one connection: use it from one thread at a time. Several processes may open the
//   same file; a writer waits up to OpenMode::busy_timeout_ms for another, then throws Busy.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/database/records.h"
#include "nf/database/result_source.h"

namespace nf::db {

/// `PRAGMA application_id` of an nfbench database: "NFB1" in ASCII.
inline constexpr std::int32_t kApplicationId = 0x4E464231;
/// `PRAGMA user_version` this build writes; older files are migrated up to it.
inline constexpr int kSchemaVersion = 8;

enum class StoreErrorKind {
  kNotFound,         ///< file missing and create_if_missing is false (or read-only)
  kNotSqlite,        ///< not an SQLite database file (bad header / SQLITE_NOTADB)
  kNotNfbench,       ///< an SQLite database of another application
  kSchemaTooNew,     ///< user_version newer than kSchemaVersion
  kNeedsMigration,   ///< an older schema where the file itself must be at this build's (publish)
  kReadOnly,         ///< writing needed but the file, its directory or the Store is read-only
  kBusy,             ///< locked by another connection beyond the busy timeout
  kCorrupt,          ///< integrity or chunk-check failure, SQLITE_CORRUPT
  kInvalidArgument,  ///< bad input: names the field
  kNoSuchRow,        ///< unknown campaign / trial id
  kConflict,         ///< state does not allow the operation (e.g. trial already finished)
  kSql,              ///< any other SQLite error
};
const char* toString(StoreErrorKind kind);

class StoreError : public std::runtime_error {
 public:
  StoreError(StoreErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  StoreErrorKind kind() const noexcept { return kind_; }

 private:
  StoreErrorKind kind_;
};

struct OpenMode {
  /// false for readers (report, reprocess): a missing file, an empty one or an SQLite file without
  /// a schema is refused, never created or initialised.
  bool create_if_missing = true;
  bool read_only = false;  ///< open with SQLITE_OPEN_READONLY; every write throws ReadOnly
  int busy_timeout_ms = 5000;
  /// The longest one statement may run before it is stopped (the progress handler; a crafted view
  /// or trigger that never ends). Ordinary statements take milliseconds.
  int query_budget_ms = 60000;
};

/// Registers the flag the process sets when it is asked to stop (nfbench run's SIGINT/SIGTERM);
/// nullptr unregisters. Every connection's progress handler reads it: a statement still running
/// half a second after it turned true is stopped, so a hung query cannot outlive the signal, while
/// the short writes that record the stop (trial aborted, events) still go through.
void setStopFlag(const std::atomic<bool>* flag);

/// What Store::migrateFile did: `from` == `to` when the file was already current (no backup).
struct MigrationOutcome {
  int from = 0;
  int to = 0;
  std::string backup;  ///< the backup's path, "" when none was made
};

class Store : public ResultSource {
 public:
  /// Opens (or creates) the database at `path`; ":memory:" gives a private in-memory database.
  static Store open(const std::string& path, OpenMode mode = {});

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;
  ~Store() override;

  const std::string& path() const;
  std::string label() const override { return path(); }
  bool readOnly() const;
  int schemaVersion() const;  ///< user_version of the open file (== kSchemaVersion when writable)
  /// True when the file has an older schema and was opened read-only: what is read is a private
  /// copy migrated to kSchemaVersion (schemaVersion() is still the file's), made at open.
  bool readsMigratedCopy() const;
  /// One line saying so, naming the file and both versions, for the reader to show once; "" when
  /// the file is read as it is.
  std::string migratedCopyNotice() const;
  /// Brings the file at `path` to kSchemaVersion in place (`nfbench db migrate`): it is checked as
  /// every open checks it (the schema trust check at its own version included), copied whole to
  /// `backup_path` (default "PATH.schema-N.bak"; never overwritten, like backupTo) while still at
  /// version N, then migrated in one transaction. A file already at kSchemaVersion is left alone,
  /// with no backup. A file or directory that is not writable is refused before the backup.
  static MigrationOutcome migrateFile(const std::string& path, const std::string& backup_path = "");

  // ---- campaigns ----
  RowId createCampaign(const NewCampaign& campaign);  ///< status 'planned'; devices stored
  void setCampaignStatus(RowId campaign_id, CampaignStatus status);
  std::optional<CampaignRecord> campaign(RowId campaign_id) const override;
  std::vector<CampaignRecord> campaigns() const override;  ///< oldest first
  std::optional<RowId> latestCampaignId() const override;
  void addDevice(RowId campaign_id, const DeviceIdentity& device);

  // ---- trials ----
  /// Inserts the plan's trials (status 'planned') in one transaction; returns ids in input order.
  /// Refuses duplicate indices (InvalidArgument naming the index).
  std::vector<RowId> insertPlannedTrials(RowId campaign_id, const std::vector<PlannedTrial>& trials);
  /// status 'running', attempts = attempt (>= 1), started_utc = now. Conflict if finished.
  void markRunning(RowId trial_id, int attempt);
  /// Writes everything of a finished trial in ONE transaction (see the contract above).
  /// Conflict if the trial is already finished (so a trial is never stored twice).
  void finishTrial(const TrialResultRecord& record);
  void markFailed(RowId trial_id, const std::string& reason);   ///< Conflict if finished
  void markAborted(RowId trial_id, const std::string& reason);  ///< Conflict if finished
  /// The same with the cause's columns (v6); its detail is the reason.
  void markFailed(RowId trial_id, const StoredStopCause& cause);
  void markAborted(RowId trial_id, const StoredStopCause& cause);
  /// Not-finished plan trials in plan order: planned, running (interrupted), aborted, and failed
  /// with attempts < max_attempts. Derived (reprocessed) rows never appear.
  std::vector<TrialRow> pendingTrials(RowId campaign_id, int max_attempts = 1 << 30) const;
  std::vector<TrialRow> trials(RowId campaign_id) const override;  ///< all plan trials, plan order
  std::optional<TrialRow> trial(RowId trial_id) const;

  // ---- results and raw data ----
  /// Finished trials with their result columns, plan order (derived rows after their original
  /// when include_derived).
  std::vector<FinishedTrial> finishedTrials(RowId campaign_id, bool include_derived = false) const override;
  std::optional<StoredResult> trialResult(RowId trial_id) const;
  std::vector<SeriesRow> trialSeries(RowId trial_id) const;
  /// Raw samples of a trial (of its original for a derived row); Corrupt naming trial and chunk
  /// if a chunk fails its check.
  std::vector<nf::est::ImuSample> readRecording(RowId trial_id) const;
  RecordingInfo recordingInfo(RowId trial_id) const;
  /// The stored chunks of a trial's own recording (none for a derived row), chunk order, as
  /// stored: for copying to the lab store without decoding.
  std::vector<RecordingChunk> recordingChunks(RowId trial_id) const;
  std::optional<BusLog> busLog(RowId trial_id) const;

  /// Stores a reprocessed result as a new finished trial row linked to `original_trial_id`
  /// (same campaign, index, azimuth, repeat); returns its id. The raw data stays with the original.
  RowId insertDerivedResult(RowId original_trial_id, const DerivedResult& derived);
  std::vector<TrialRow> derivedTrials(RowId original_trial_id) const;

  // ---- events, Allan, noise fits, plots ----
  RowId addEvent(RowId campaign_id, std::optional<RowId> trial_id, const EventRecord& event);
  std::vector<StoredEvent> events(RowId campaign_id) const override;
  RowId storeAllanCurve(const AllanCurveRecord& curve);  ///< returns the curve id
  std::vector<AllanCurveRecord> allanCurves(std::optional<RowId> campaign_id) const override;
  RowId storeNoiseFit(const NoiseFitRecord& fit);
  std::vector<NoiseFitRecord> noiseFits(std::optional<RowId> campaign_id) const override;
  RowId storePlot(const PlotRecord& plot);
  std::vector<PlotRecord> plots(std::optional<RowId> campaign_id) const;

  // ---- ownership locks ----
  /// Takes the lock on `resource` ("campaign:12", "turntable:tcp://…") for this process, in one
  /// transaction. Returns nullopt when taken (also when this process held it, or the holder is
  /// stale: on this host, and its pid is gone or belongs to a newer process or an earlier boot);
  /// otherwise the live holder, and nothing is written. A lock of another host is live until that
  /// host releases it or it is broken with breakLock().
  std::optional<LockHolder> tryLock(const std::string& resource, std::optional<RowId> campaign_id = std::nullopt);
  /// Releases a lock this process holds (a no-op otherwise).
  void unlock(const std::string& resource);
  /// Removes the lock whoever holds it (the operator's override for a lock of a dead host).
  void breakLock(const std::string& resource);
  std::vector<LockHolder> locks() const;

  // ---- maintenance ----
  /// Result of `PRAGMA integrity_check` ("ok" when sound; otherwise its messages joined by "; ").
  std::string integrityCheck() const;
  bool integrityOk() const { return integrityCheck() == "ok"; }
  /// A consistent copy of the whole database into the new file `out_path` (SQLite's online backup
  /// API, one read transaction: safe while a campaign writes). Refuses a path that exists (never
  /// overwrites) or whose directory is not writable; the copy appears under its name only once
  /// complete, as one self-contained file (rollback journal mode, no -wal to carry along).
  /// A Store reading a migrated copy backs up the file as it is, at its own schema version.
  void backupTo(const std::string& out_path) const;

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl);
  // open() with the choice for an older file opened read-only: a migrated copy (every reader), or
  // as it is (migrateFile's backup, which copies pages and reads no rows).
  static std::unique_ptr<Impl> openChecked(const std::string& path, const OpenMode& mode, bool copy_older);
  std::unique_ptr<Impl> impl_;
};

/// The identity of this process as lock holders record it: pid, and boot id, start time and
/// machine id (/proc, /etc/machine-id), so a recycled pid, a reboot or a new host name is not
/// taken for the holder.
LockHolder thisProcess();
/// Why `holder`'s lock is stale, in a few words ("pid 4242 is not running", "this host has
/// restarted since (another boot id)"), or "" while it may be live. A lock of this machine (its
/// machine id; else its boot id or host name) is stale when it was taken in an earlier boot, or
/// its pid is not running or now runs a later process; another machine's is never stale here.
std::string staleReason(const LockHolder& holder);
/// Whether staleReason() has a reason.
bool holderIsGone(const LockHolder& holder);

/// This host's name (gethostname), for Provenance::host.
std::string hostName();
/// A random UUID (version 4, RFC 4122) from the kernel's random source (getrandom), lower-case
/// "xxxxxxxx-xxxx-4xxx-[89ab]xxx-xxxxxxxxxxxx": the global id of a campaign or trial.
std::string newUuid();
/// Current UTC time as ISO-8601 with milliseconds, e.g. "2026-12-13T23:29:00.123Z".
std::string nowUtc();

}  // namespace nf::db
