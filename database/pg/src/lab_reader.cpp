// LabReader: the lab store as a report source (the same records as the SQLite store gives).
#include <map>
#include <utility>

#include "lab_common.h"

namespace nf::db::pg {

using detail::toDouble;
using detail::toOptDouble;
using detail::toText;

struct LabReader::Impl {
  std::string conninfo;
  std::unique_ptr<pqxx::connection> conn;

  template <class F>
  auto guarded(const std::string& what, F&& f) const -> decltype(f(std::declval<pqxx::work&>())) {
    try {
      pqxx::work w(*conn);
      auto out = f(w);
      w.commit();
      return out;
    } catch (const LabError&) {
      throw;
    } catch (const std::exception& e) {
      throw detail::labError(conninfo, what, e);
    }
  }
};

namespace {

constexpr const char* kCampaignColumns =
    "SELECT id, name, plan_json, parameters_json, nfbench_version, host, started_utc, created_utc, status, "
    "uut_model, uut_serial, operator_name, uuid::text, bench_id FROM campaigns";

// Only finished trials are published, so every row is 'finished' with its result columns.
constexpr const char* kTrialColumns =
    "SELECT id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, attempts, derived_from_trial_id, "
    "tuning_json, uuid::text, started_utc, finished_utc, duration_s, final_heading_deg, heading_sigma_deg, "
    "reference_heading_deg, reference_source, heading_error_deg, converge_time_s, predicted_sigma_deg, frames, "
    "samples, dropped, duplicated, out_of_order, crc_errors, bad_dlc, gaps, bad_lines, max_gap_s, jitter_rms_s, "
    "gates_json, notes, timing_method, poll_rtt_median_ms, poll_rtt_p99_ms, poll_rtt_jitter_ms, poll_spikes, "
    "imu_clock_ppm, imu_clock_resyncs, angle_residual_deg, timing_cost_deg, unit FROM trials";

void prepareStatements(pqxx::connection& c) {
  c.prepare("campaign", std::string(kCampaignColumns) + " WHERE id = $1");
  c.prepare("campaigns", std::string(kCampaignColumns) + " ORDER BY started_utc, id");
  c.prepare("latest", "SELECT id FROM campaigns ORDER BY started_utc DESC, id DESC LIMIT 1");
  c.prepare("devices", "SELECT role, identity FROM devices WHERE campaign_id = $1 ORDER BY position");
  c.prepare("all_devices", "SELECT campaign_id, role, identity FROM devices ORDER BY campaign_id, position");
  c.prepare("trials", std::string(kTrialColumns) +
                          " WHERE campaign_id = $1 AND ($2 OR derived_from_trial_id IS NULL) "
                          "ORDER BY trial_index, unit, derived_from_trial_id IS NOT NULL, id");
  c.prepare("units", "SELECT unit, serial, model FROM campaign_units WHERE campaign_id = $1 ORDER BY unit");
  c.prepare("all_units", "SELECT campaign_id, unit, serial, model FROM campaign_units ORDER BY campaign_id, unit");
  c.prepare("events",
            "SELECT e.id, e.campaign_id, t.id, e.time_utc, e.kind, e.message, e.unit FROM events e "
            "LEFT JOIN trials t ON t.uuid = e.trial_uuid WHERE e.campaign_id = $1 ORDER BY e.source_id");
  c.prepare("curves",
            "SELECT c.id, c.dataset, c.campaign_id, t.id, c.unit FROM allan_curves c "
            "LEFT JOIN trials t ON t.uuid = c.trial_uuid WHERE $1::bigint IS NULL OR c.campaign_id = $1 "
            "ORDER BY c.campaign_id, c.source_id");
  c.prepare("points",
            "SELECT tau_s, adev, adev_lo, adev_hi, n FROM allan_points WHERE curve_id = $1 ORDER BY position");
  c.prepare("fits",
            "SELECT f.id, f.dataset, f.campaign_id, t.id FROM noise_fits f "
            "LEFT JOIN trials t ON t.uuid = f.trial_uuid WHERE $1::bigint IS NULL OR f.campaign_id = $1 "
            "ORDER BY f.campaign_id, f.source_id");
  c.prepare("series", "SELECT t_s, heading_deg, sigma_deg FROM trial_series WHERE trial_id = $1 ORDER BY t_s");
  c.prepare("terms", "SELECT term, value, lo, hi, unit FROM noise_terms WHERE fit_id = $1 ORDER BY position");
}

std::optional<RowId> optId(const pqxx::field& f) {
  if (f.is_null()) return std::nullopt;
  return f.as<RowId>();
}

CampaignRecord readCampaign(const pqxx::row& r) {
  CampaignRecord c;
  c.id = r[0].as<RowId>();
  c.name = toText(r[1]);
  c.plan_json = toText(r[2]);
  c.parameters_json = toText(r[3]);
  c.provenance.nfbench_version = toText(r[4]);
  c.provenance.host = toText(r[5]);
  c.provenance.started_utc = toText(r[6]);
  c.created_utc = toText(r[7]);
  c.status = campaignStatusFromString(toText(r[8]));
  c.provenance.uut_model = toText(r[9]);
  c.provenance.uut_serial = toText(r[10]);
  c.provenance.operator_name = toText(r[11]);
  c.uuid = toText(r[12]);
  c.provenance.bench_id = toText(r[13]);
  return c;
}

FinishedTrial readTrial(const pqxx::row& r) {
  FinishedTrial out;
  TrialRow& t = out.row;
  t.id = r[0].as<RowId>();
  t.campaign_id = r[1].as<RowId>();
  t.index = r[2].as<int>();
  t.azimuth_deg = toDouble(r[3]);
  t.algorithm = toText(r[4]);
  t.repeat = r[5].as<int>();
  t.status = TrialStatus::kFinished;
  t.attempts = r[6].as<int>();
  t.derived_from_trial_id = optId(r[7]);
  t.tuning_json = toText(r[8]);
  t.uuid = toText(r[9]);
  StoredResult& res = out.result;
  int i = 10;
  res.started_utc = toText(r[i++]);
  res.finished_utc = toText(r[i++]);
  res.duration_s = toDouble(r[i++]);
  res.final_heading_deg = toDouble(r[i++]);
  res.heading_sigma_deg = toDouble(r[i++]);
  res.reference_heading_deg = toDouble(r[i++]);
  res.reference_source = referenceSourceFromString(toText(r[i++]));
  res.heading_error_deg = toDouble(r[i++]);
  res.converge_time_s = toOptDouble(r[i++]);
  res.predicted_sigma_deg = toOptDouble(r[i++]);
  IntegrityCounters& c = res.integrity;
  for (std::int64_t* v : {&c.frames, &c.samples, &c.dropped, &c.duplicated, &c.out_of_order, &c.crc_errors, &c.bad_dlc,
                          &c.gaps, &c.bad_lines}) {
    *v = r[i].is_null() ? 0 : r[i].as<std::int64_t>();
    ++i;
  }
  c.max_gap_s = toDouble(r[i++]);
  c.jitter_rms_s = toDouble(r[i++]);
  res.gates_json = toText(r[i++]);
  res.notes = toText(r[i++]);
  TimingColumns& tc = res.timing;
  tc.method = toText(r[i++]);
  const auto opt_int = [&](const pqxx::field& f) {
    return f.is_null() ? std::nullopt : std::optional<std::int64_t>(f.as<std::int64_t>());
  };
  tc.poll_rtt_median_ms = toOptDouble(r[i++]);
  tc.poll_rtt_p99_ms = toOptDouble(r[i++]);
  tc.poll_rtt_jitter_ms = toOptDouble(r[i++]);
  tc.poll_spikes = opt_int(r[i++]);
  tc.imu_clock_ppm = toOptDouble(r[i++]);
  tc.imu_clock_resyncs = opt_int(r[i++]);
  tc.angle_residual_deg = toOptDouble(r[i++]);
  tc.timing_cost_deg = toOptDouble(r[i++]);
  t.unit = r[i++].as<int>();  // (lab schema 3)
  return out;
}

}  // namespace

std::unique_ptr<LabReader> LabReader::open(const std::string& conninfo, double network_timeout_s) {
  auto impl = std::make_unique<Impl>();
  impl->conninfo = conninfo;
  impl->conn = detail::connect(conninfo, network_timeout_s);
  int version = 0;
  try {
    version = detail::schemaVersionOf(*impl->conn);
    prepareStatements(*impl->conn);
  } catch (const std::exception& e) {
    throw detail::labError(conninfo, "cannot read the schema version", e);
  }
  if (version == 0)
    throw LabError("lab store '" + redactConninfo(conninfo) + "' holds no nfbench schema: nothing was published to it");
  if (version > kLabSchemaVersion) {
    throw LabError("lab store '" + redactConninfo(conninfo) + "' has schema version " + std::to_string(version) +
                   ", newer than this nfbench's " + std::to_string(kLabSchemaVersion) + ": use a newer nfbench");
  }
  if (version < kLabSchemaVersion) {
    throw LabError("lab store '" + redactConninfo(conninfo) + "' has schema version " + std::to_string(version) +
                   "; publish to it once with this nfbench to migrate it to " + std::to_string(kLabSchemaVersion));
  }
  return std::unique_ptr<LabReader>(new LabReader(std::move(impl)));
}

LabReader::LabReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LabReader::~LabReader() = default;

std::string LabReader::label() const {
  return redactConninfo(impl_->conninfo);
}

std::optional<RowId> LabReader::latestCampaignId() const {
  return impl_->guarded("find the latest campaign", [](pqxx::work& w) -> std::optional<RowId> {
    const pqxx::result r = w.exec_prepared("latest");
    if (r.empty()) return std::nullopt;
    return r[0][0].as<RowId>();
  });
}

std::optional<CampaignRecord> LabReader::campaign(RowId campaign_id) const {
  return impl_->guarded("read campaign " + std::to_string(campaign_id),
                        [&](pqxx::work& w) -> std::optional<CampaignRecord> {
                          const pqxx::result r = w.exec_prepared("campaign", campaign_id);
                          if (r.empty()) return std::nullopt;
                          CampaignRecord c = readCampaign(r[0]);
                          for (const pqxx::row& d : w.exec_prepared("devices", campaign_id)) {
                            c.provenance.devices.push_back({toText(d[0]), toText(d[1])});
                          }
                          for (const pqxx::row& u : w.exec_prepared("units", campaign_id)) {
                            c.units.push_back({u[0].as<int>(), toText(u[1]), toText(u[2])});
                          }
                          return c;
                        });
}

std::vector<CampaignRecord> LabReader::campaigns() const {
  return impl_->guarded("list campaigns", [](pqxx::work& w) {
    std::vector<CampaignRecord> out;
    std::map<RowId, std::size_t> at;
    for (const pqxx::row& r : w.exec_prepared("campaigns")) {
      at[r[0].as<RowId>()] = out.size();
      out.push_back(readCampaign(r));
    }
    for (const pqxx::row& d : w.exec_prepared("all_devices")) {
      const auto it = at.find(d[0].as<RowId>());
      if (it != at.end()) out[it->second].provenance.devices.push_back({toText(d[1]), toText(d[2])});
    }
    for (const pqxx::row& u : w.exec_prepared("all_units")) {
      const auto it = at.find(u[0].as<RowId>());
      if (it != at.end()) out[it->second].units.push_back({u[1].as<int>(), toText(u[2]), toText(u[3])});
    }
    return out;
  });
}

std::vector<TrialRow> LabReader::trials(RowId campaign_id) const {
  std::vector<TrialRow> out;
  for (FinishedTrial& t : finishedTrials(campaign_id, false)) out.push_back(std::move(t.row));
  return out;
}

std::vector<FinishedTrial> LabReader::finishedTrials(RowId campaign_id, bool include_derived) const {
  return impl_->guarded("list the trials of campaign " + std::to_string(campaign_id), [&](pqxx::work& w) {
    std::vector<FinishedTrial> out;
    for (const pqxx::row& r : w.exec_prepared("trials", campaign_id, include_derived)) out.push_back(readTrial(r));
    return out;
  });
}

std::vector<SeriesRow> LabReader::trialSeries(RowId trial_id) const {
  return impl_->guarded("read the series of trial " + std::to_string(trial_id), [&](pqxx::work& w) {
    std::vector<SeriesRow> out;
    for (const pqxx::row& r : w.exec_prepared("series", trial_id)) {
      out.push_back({toDouble(r[0]), toDouble(r[1]), toDouble(r[2])});
    }
    return out;
  });
}

std::vector<StoredEvent> LabReader::events(RowId campaign_id) const {
  return impl_->guarded("list the events of campaign " + std::to_string(campaign_id), [&](pqxx::work& w) {
    std::vector<StoredEvent> out;
    for (const pqxx::row& r : w.exec_prepared("events", campaign_id)) {
      // The lab store keeps an event's text, not its severity or stop cause (docs/lab-store.md).
      EventRecord e;
      e.time_utc = toText(r[3]);
      e.kind = toText(r[4]);
      e.message = toText(r[5]);
      if (!r[6].is_null()) e.unit = r[6].as<int>();
      out.push_back({r[0].as<RowId>(), r[1].as<RowId>(), optId(r[2]), std::move(e)});
    }
    return out;
  });
}

std::vector<AllanCurveRecord> LabReader::allanCurves(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list Allan curves", [&](pqxx::work& w) {
    std::vector<AllanCurveRecord> out;
    for (const pqxx::row& r : w.exec_prepared("curves", campaign_id)) {
      AllanCurveRecord c;
      c.id = r[0].as<RowId>();
      c.dataset = toText(r[1]);
      c.campaign_id = optId(r[2]);
      c.trial_id = optId(r[3]);
      c.unit = toText(r[4]);
      out.push_back(std::move(c));
    }
    for (AllanCurveRecord& c : out) {
      for (const pqxx::row& p : w.exec_prepared("points", c.id)) {
        c.points.push_back({toDouble(p[0]), toDouble(p[1]), toDouble(p[2]), toDouble(p[3]), p[4].as<std::int64_t>()});
      }
    }
    return out;
  });
}

std::vector<NoiseFitRecord> LabReader::noiseFits(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list noise fits", [&](pqxx::work& w) {
    std::vector<NoiseFitRecord> out;
    for (const pqxx::row& r : w.exec_prepared("fits", campaign_id)) {
      NoiseFitRecord f;
      f.id = r[0].as<RowId>();
      f.dataset = toText(r[1]);
      f.campaign_id = optId(r[2]);
      f.trial_id = optId(r[3]);
      out.push_back(std::move(f));
    }
    for (NoiseFitRecord& f : out) {
      for (const pqxx::row& t : w.exec_prepared("terms", f.id)) {
        f.terms.push_back({toText(t[0]), toDouble(t[1]), toDouble(t[2]), toDouble(t[3]), toText(t[4])});
      }
    }
    return out;
  });
}

}  // namespace nf::db::pg
