#pragma once
// Value types exchanged with the SQLite store (docs/database.md). Lab units at this edge: every
// field carries its unit in its name, as the database column does.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "nf/core/enum_names.h"
#include "nf/estimation/imu_sample.h"

namespace nf::db {

using RowId = std::int64_t;

// ---- campaigns --------------------------------------------------------------------------------
enum class CampaignStatus { kPlanned, kRunning, kPaused, kCompleted, kAborted };
const char* toString(CampaignStatus status);                       ///< "planned", "running", ...
CampaignStatus campaignStatusFromString(const std::string& text);  ///< throws StoreError

struct DeviceIdentity {
  std::string role;      ///< "turntable", "imu", "can-adapter", ...
  std::string identity;  ///< free text or JSON: vendor, model, serial, firmware, URL
};

struct Provenance {
  std::string nfbench_version;  ///< `git describe` of the build
  std::string host;             ///< host name of the bench PC (hostName() gives this host's)
  std::string started_utc;      ///< ISO-8601 UTC; empty = now
  std::vector<DeviceIdentity> devices;
  std::string uut_model;      ///< the unit under test's model ("" = not given)
  std::string uut_serial;     ///< its serial number (indexed: a unit's history across campaigns)
  std::string operator_name;  ///< who ran the campaign
  std::string bench_id;       ///< (v5) the bench in a lab of benches; "" = the host name
};

/// (v8) One unit of a multi-unit campaign (docs/database.md "Units"): its position in the plan's
/// `units` (the trials' `unit` column) and who it is. A single-unit campaign has none: its unit is
/// the campaign's uut_model / uut_serial, unit 0.
struct CampaignUnit {
  int unit = 0;  ///< 0-based position in the plan's units
  std::string serial;
  std::string model;
  bool operator==(const CampaignUnit& o) const { return unit == o.unit && serial == o.serial && model == o.model; }
};

struct NewCampaign {
  std::string name;             ///< optional label for lists
  std::string plan_json;        ///< the campaign plan, stored verbatim (must be valid JSON)
  std::string parameters_json;  ///< IMU/bench parameters in force (valid JSON; "{}" if none)
  Provenance provenance;
  std::vector<CampaignUnit> units;  ///< (v8) a multi-unit campaign's units; empty: one unit
};

struct CampaignRecord {
  RowId id = 0;
  std::string uuid;  ///< (v5) global id (UUID v4), the same in every store the campaign is published to
  std::string name;
  std::string plan_json;
  std::string parameters_json;
  Provenance provenance;            ///< devices filled from the devices table
  std::vector<CampaignUnit> units;  ///< (v8) a multi-unit campaign's units, unit order; empty: one unit
  std::string created_utc;
  CampaignStatus status = CampaignStatus::kPlanned;
};

// ---- trials -------------------------------------------------------------------------------------
/// planned: not started; running: markRunning() was called and nothing else since (after a crash
/// the trial stays 'running', i.e. not finished); finished: finishTrial() committed; failed /
/// aborted: markFailed() / markAborted().
enum class TrialStatus { kPlanned, kRunning, kFinished, kFailed, kAborted };
const char* toString(TrialStatus status);
TrialStatus trialStatusFromString(const std::string& text);

/// (v6) Why a trial or a run stopped, as the store keeps it (docs/database.md "Stop causes"): the
/// names of bench::StopCause's values, which this layer stores without knowing them. A row written
/// before v6 has none.
struct StoredStopCause {
  std::string kind;       ///< "gate", "turntable", "imu-silent", ... (bench::FailureKind's names)
  std::string device;     ///< "turntable", "imu", "store", "operator" or ""
  std::string hal_error;  ///< the HAL error's kind ("timeout", "connection", ...) or "" for none
  int modbus_exception = 0;
  int fault_code = 0;  ///< the turntable's fault code (hal::TurntableFault), 0 = none
  std::string action;
  bool unrecovered = false;  ///< the runner gave up waiting for the devices to recover
  std::string detail;        ///< the one line (a trial row's last_error)
  bool operator==(const StoredStopCause& o) const {
    return kind == o.kind && device == o.device && hal_error == o.hal_error && modbus_exception == o.modbus_exception &&
           fault_code == o.fault_code && action == o.action && unrecovered == o.unrecovered && detail == o.detail;
  }
};

struct PlannedTrial {
  int index = 0;  ///< position in the plan's run order (unique per campaign and unit)
  double azimuth_deg = 0.0;
  std::string algorithm;  ///< fixed | two-position | continuous | continuous-ext
  int repeat = 0;
  int unit = 0;  ///< (v8) the unit whose trial it is (CampaignUnit::unit); 0 for a single unit
};

struct TrialRow {
  RowId id = 0;
  RowId campaign_id = 0;
  int index = 0;
  /// (v8) the unit whose result the row holds: every unit of a multi-unit campaign has its own row
  /// of each plan trial (its own status, attempts and result); 0 for a single unit and before v8
  int unit = 0;
  double azimuth_deg = 0.0;
  std::string algorithm;
  int repeat = 0;
  TrialStatus status = TrialStatus::kPlanned;
  int attempts = 0;                            ///< last attempt number given to markRunning (0 = never run)
  std::string last_error;                      ///< reason of the last markFailed / markAborted
  std::optional<RowId> derived_from_trial_id;  ///< set for reprocessed results
  std::string tuning_json;                     ///< reprocess tuning ("" for plan trials)
  std::string uuid;                            ///< (v5) global id (UUID v4), also for derived rows
  /// (v6) the cause of the last markFailed / markAborted, detail = last_error; none before v6 or
  /// when the caller gave only a reason
  std::optional<StoredStopCause> stop_cause;
};

/// Where a trial's reference heading came from: one type from the plan (bench.reference) to the
/// stored column, so the plan's names and the stored ones are the same table.
enum class ReferenceSource { kTruth, kSurveyed, kMeanOfTrials };
inline constexpr EnumNames<ReferenceSource, 3> kReferenceSourceNames = {
    {{ReferenceSource::kTruth, "truth"},
     {ReferenceSource::kSurveyed, "surveyed"},
     {ReferenceSource::kMeanOfTrials, "mean-of-trials"}}};
static_assert(namesAreUnique(kReferenceSourceNames));
const char* toString(ReferenceSource source);  ///< "truth" | "surveyed" | "mean-of-trials"
ReferenceSource referenceSourceFromString(const std::string& text);

/// Frame/sample integrity counters of one trial's IMU stream (hal/can's statistics).
struct IntegrityCounters {
  std::int64_t frames = 0;
  std::int64_t samples = 0;
  std::int64_t dropped = 0;
  std::int64_t duplicated = 0;
  std::int64_t out_of_order = 0;
  std::int64_t crc_errors = 0;
  std::int64_t bad_dlc = 0;
  std::int64_t gaps = 0;
  double max_gap_s = 0.0;
  double jitter_rms_s = 0.0;
  std::int64_t bad_lines = 0;  ///< (v3) transport lines/records that did not parse, dropped
};

/// The holder of an ownership lock (Store::tryLock).
struct LockHolder {
  std::string resource;
  std::optional<RowId> campaign_id;
  std::int64_t pid = 0;
  std::string host;
  /// "BOOT_ID:START_TICKS:MACHINE_ID" of the holder (/proc/PID/stat field 22, /etc/machine-id);
  /// locks of older builds have no machine id.
  std::string process_start;
  std::string acquired_utc;
};

/// The result columns of a trial row.
/// How a trial put the table angle on IMU time, and what its timing cost (docs/bench.md "Timing
/// without a latch"); absent in trials stored before schema 6.
struct TimingColumns {
  std::string method;  ///< "latch", "timed", "last-sample"; empty: not recorded
  std::optional<double> poll_rtt_median_ms;
  std::optional<double> poll_rtt_p99_ms;
  std::optional<double> poll_rtt_jitter_ms;
  std::optional<std::int64_t> poll_spikes;
  std::optional<double> imu_clock_ppm;  ///< the IMU's clock against the host's
  std::optional<std::int64_t> imu_clock_resyncs;
  std::optional<double> angle_residual_deg;  ///< the angle-on-time model's RMS residual
  std::optional<double> timing_cost_deg;     ///< heading the timing may cost, 1σ
};

struct StoredResult {
  double final_heading_deg = 0.0;
  double heading_sigma_deg = 0.0;  ///< σ the filter reports
  double reference_heading_deg = 0.0;
  ReferenceSource reference_source = ReferenceSource::kTruth;
  double heading_error_deg = 0.0;             ///< final - reference, wrapped to (-180, 180]
  std::optional<double> converge_time_s;      ///< none if the gate was never met
  std::optional<double> predicted_sigma_deg;  ///< predicted true-error σ (covariance analysis)
  IntegrityCounters integrity;
  std::string started_utc;   ///< ISO-8601 UTC; empty = the time of markRunning()
  std::string finished_utc;  ///< ISO-8601 UTC; empty = now
  double duration_s = 0.0;   ///< trial duration in IMU time
  std::string gates_json;    ///< pass/fail gates with values (valid JSON or empty)
  std::string notes;
  TimingColumns timing;
};

/// One point of the 1 Hz series (stored one row per point, table trial_series).
struct SeriesRow {
  double t_s = 0.0;
  double heading_deg = 0.0;
  double sigma_deg = 0.0;
};

/// Quantisation of a raw IMU recording (docs/database.md "BLOB layout"); every chunk row stores
/// its LSBs. The defaults for dtheta and dv are the CAN IMU protocol's (docs/can-imu-protocol.md
/// §4, nf::hal::can::kDthetaLsb / kDvLsb; a test checks they agree), so samples decoded from CAN
/// frames (raw · LSB) come back bit-exact.
struct RecordingFormat {
  double sample_rate_hz = 100.0;
  double angle_lsb_rad = 1e-10;       ///< dtheta quantum
  double dv_lsb_m_s = 1e-9;           ///< dv quantum
  double table_angle_lsb_rad = 1e-9;  ///< encoder angle quantum
  double time_lsb_s = 1e-9;           ///< t and dt quantum
  std::size_t chunk_samples = 6000;   ///< samples per BLOB chunk
};

struct BusLog {
  std::string format;              ///< e.g. "candump-l", "slcan"
  std::vector<std::uint8_t> data;  ///< the log bytes as the transport wrote them
};

/// (v6) How loudly a display shows an event: an alarm is something that failed (a device fault, a
/// failed trial, a failing verdict), shown red.
enum class EventSeverity { kInfo, kAlarm };
inline constexpr EnumNames<EventSeverity, 2> kEventSeverityNames = {
    {{EventSeverity::kInfo, "info"}, {EventSeverity::kAlarm, "alarm"}}};
static_assert(namesAreUnique(kEventSeverityNames));

struct EventRecord {
  // A constructor, not an aggregate: `{time, kind, message}` stays the short form, the v6 fields
  // defaulted (an aggregate would warn on every brace list that leaves them out).
  EventRecord(std::string when_utc = {}, std::string event_kind = {}, std::string text = {},
              EventSeverity level = EventSeverity::kInfo, std::optional<StoredStopCause> stop = std::nullopt)
      : time_utc(std::move(when_utc)),
        kind(std::move(event_kind)),
        message(std::move(text)),
        severity(level),
        cause(std::move(stop)) {}
  std::string time_utc;  ///< ISO-8601 UTC; empty = now
  std::string kind;      ///< connect | disconnect | fault | retry | pause | resume | abort | info | trial
  std::string message;
  EventSeverity severity = EventSeverity::kInfo;  ///< (v6)
  std::optional<StoredStopCause> cause;           ///< (v6) a trial's failure, a run's stop
  /// (v8) the unit the event is about (CampaignUnit::unit) in a multi-unit campaign; none: the
  /// campaign's or the table's, and every event of a single-unit campaign
  std::optional<int> unit;
};

struct StoredEvent {
  RowId id = 0;
  RowId campaign_id = 0;
  std::optional<RowId> trial_id;
  EventRecord event;
};

/// Everything finishTrial() writes, in one transaction.
struct TrialResultRecord {
  RowId trial_id = 0;
  StoredResult result;
  std::vector<SeriesRow> series;
  std::vector<nf::est::ImuSample> raw_samples;  ///< move it in; empty = no recording stored
  RecordingFormat recording_format;
  std::optional<BusLog> bus_log;
  std::vector<EventRecord> events;  ///< stored with this trial's id
};

/// A reprocessed result: the original's raw data run through another algorithm or tuning.
struct DerivedResult {
  std::string algorithm;
  std::string tuning_json;  ///< valid JSON or empty
  StoredResult result;
  std::vector<SeriesRow> series;
};

struct FinishedTrial {
  TrialRow row;
  StoredResult result;
};

/// One stored chunk of a raw recording as it is in the file (docs/database.md "BLOB layout"), for
/// copying it elsewhere without decoding.
struct RecordingChunk {
  std::int64_t chunk_index = 0;
  std::int64_t first_seq = 0;
  std::int64_t sample_count = 0;
  double t0_s = 0.0;
  RecordingFormat format;  ///< chunk_samples is not stored: left at its default
  std::int64_t encoding = 0;
  std::uint32_t crc32 = 0;
  std::vector<std::uint8_t> data;
};

struct RecordingInfo {
  std::size_t chunks = 0;
  std::size_t samples = 0;
  std::size_t blob_bytes = 0;  ///< sum of the BLOB sizes
};

// ---- Allan, noise fits, plots ----------------------------------------------------------------
struct AllanPoint {
  double tau_s = 0.0;
  double adev = 0.0;  ///< in the unit of the curve
  double adev_lo = 0.0;
  double adev_hi = 0.0;
  std::int64_t n = 0;  ///< number of terms averaged
};

struct AllanCurveRecord {
  std::string dataset;  ///< e.g. "gyro-x raw", "east-gyro compensated"
  std::optional<RowId> campaign_id;
  std::optional<RowId> trial_id;
  std::string unit;  ///< unit of adev, e.g. "deg/h"
  std::vector<AllanPoint> points;
  RowId id = 0;  ///< set by the store when read (storeAllanCurve ignores it)
};

struct NoiseTermRecord {
  std::string term;  ///< e.g. "arw", "bias_instability", "rrw", "quantization"
  double value = 0.0;
  double lo = 0.0;
  double hi = 0.0;
  std::string unit;  ///< e.g. "deg/sqrt(h)"
};

struct NoiseFitRecord {
  std::string dataset;
  std::optional<RowId> campaign_id;
  std::optional<RowId> trial_id;
  std::vector<NoiseTermRecord> terms;
  RowId id = 0;  ///< set by the store when read (storeNoiseFit ignores it)
};

struct PlotRecord {
  RowId id = 0;                      ///< set by the store
  std::optional<RowId> campaign_id;  ///< owner: campaign and/or trial
  std::optional<RowId> trial_id;
  std::string kind;    ///< e.g. "allan", "convergence"
  std::string format;  ///< png | svg | pdf
  std::vector<std::uint8_t> data;
};

}  // namespace nf::db
