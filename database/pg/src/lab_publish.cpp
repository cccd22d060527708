// publish(): copy a bench's SQLite file to the lab store, idempotently (docs/lab-store.md
// "Publish guarantees").
#include <map>
#include <set>

#include "lab_common.h"

namespace nf::db::pg {
namespace {

using detail::arrayOf;
using detail::num;

void prepareStatements(pqxx::connection& c) {
  c.prepare("campaign_insert",
            "INSERT INTO campaigns (uuid, bench_id, name, plan_json, parameters_json, nfbench_version, host, "
            "started_utc, created_utc, status, uut_model, uut_serial, operator_name) "
            "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13) "
            "ON CONFLICT (uuid) DO NOTHING RETURNING id");
  c.prepare("campaign_find", "SELECT id, status, bench_id FROM campaigns WHERE uuid = $1");
  c.prepare("campaign_status", "UPDATE campaigns SET status = $2 WHERE id = $1 AND status <> $2");
  c.prepare("device_insert",
            "INSERT INTO devices (campaign_id, position, bench_id, role, identity) VALUES ($1, $2, $3, $4, $5) "
            "ON CONFLICT DO NOTHING");
  c.prepare("trials_present", "SELECT uuid::text, id FROM trials WHERE campaign_id = $1");
  c.prepare("raw_present",
            "SELECT DISTINCT r.trial_id FROM imu_recordings r JOIN trials t ON t.id = r.trial_id "
            "WHERE t.campaign_id = $1");
  c.prepare("trial_insert",
            "INSERT INTO trials (uuid, bench_id, campaign_id, trial_index, azimuth_deg, algorithm, repeat, attempts, "
            "derived_from_trial_id, tuning_json, started_utc, finished_utc, duration_s, final_heading_deg, "
            "heading_sigma_deg, reference_heading_deg, reference_source, heading_error_deg, converge_time_s, "
            "predicted_sigma_deg, frames, samples, dropped, duplicated, out_of_order, crc_errors, bad_dlc, gaps, "
            "bad_lines, max_gap_s, jitter_rms_s, gates_json, notes, timing_method, poll_rtt_median_ms, "
            "poll_rtt_p99_ms, poll_rtt_jitter_ms, poll_spikes, imu_clock_ppm, imu_clock_resyncs, angle_residual_deg, "
            "timing_cost_deg, unit) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, "
            "$17, $18, $19, $20, $21, $22, $23, $24, $25, $26, $27, $28, $29, $30, $31, $32, $33, $34, $35, $36, "
            "$37, $38, $39, $40, $41, $42, $43) ON CONFLICT (uuid) DO NOTHING RETURNING id");
  c.prepare("unit_insert",
            "INSERT INTO campaign_units (campaign_id, unit, bench_id, serial, model) VALUES ($1, $2, $3, $4, $5) "
            "ON CONFLICT DO NOTHING");
  c.prepare("series_insert",
            "INSERT INTO trial_series (trial_id, bench_id, t_s, heading_deg, sigma_deg) "
            "SELECT $1, $2, * FROM unnest($3::float8[], $4::float8[], $5::float8[])");
  c.prepare("chunk_insert",
            "INSERT INTO imu_recordings (trial_id, chunk_index, bench_id, first_seq, sample_count, t0_s, "
            "sample_rate_hz, angle_lsb_rad, dv_lsb_m_s, table_angle_lsb_rad, time_lsb_s, encoding, crc32, data) "
            "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14) ON CONFLICT DO NOTHING");
  c.prepare("bus_log_insert",
            "INSERT INTO trial_bus_logs (trial_id, bench_id, format, data) VALUES ($1, $2, $3, $4) "
            "ON CONFLICT DO NOTHING");
  c.prepare("events_insert",
            "INSERT INTO events (campaign_id, bench_id, source_id, trial_uuid, time_utc, kind, message, unit) "
            "SELECT $1, $2, * FROM unnest($3::bigint[], $4::uuid[], $5::text[], $6::text[], $7::text[], "
            "$8::int[]) "
            "ON CONFLICT (campaign_id, source_id) DO NOTHING");
  c.prepare("curve_insert",
            "INSERT INTO allan_curves (campaign_id, source_id, bench_id, trial_uuid, dataset, unit) "
            "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (campaign_id, source_id) DO NOTHING RETURNING id");
  c.prepare("points_insert",
            "INSERT INTO allan_points (curve_id, bench_id, position, tau_s, adev, adev_lo, adev_hi, n) "
            "SELECT $1, $2, * FROM unnest($3::int[], $4::float8[], $5::float8[], $6::float8[], $7::float8[], "
            "$8::bigint[])");
  c.prepare("fit_insert",
            "INSERT INTO noise_fits (campaign_id, source_id, bench_id, trial_uuid, dataset) "
            "VALUES ($1, $2, $3, $4, $5) ON CONFLICT (campaign_id, source_id) DO NOTHING RETURNING id");
  c.prepare("terms_insert",
            "INSERT INTO noise_terms (fit_id, bench_id, position, term, value, lo, hi, unit) "
            "SELECT $1, $2, * FROM unnest($3::int[], $4::text[], $5::float8[], $6::float8[], $7::float8[], "
            "$8::text[])");
}

std::optional<std::string> uuidOf(const std::map<RowId, std::string>& uuids, const std::optional<RowId>& local) {
  if (!local) return std::nullopt;
  const auto it = uuids.find(*local);
  if (it == uuids.end()) return std::nullopt;
  return it->second;
}

// A campaign's row; returns its lab id and whether it was new.
std::pair<RowId, bool> publishCampaign(pqxx::connection& c, const CampaignRecord& rec) {
  const std::string& bench = rec.provenance.bench_id;
  pqxx::work w(c);
  const pqxx::result ins =
      w.exec_prepared("campaign_insert", rec.uuid, bench, rec.name, redactPlanJson(rec.plan_json), rec.parameters_json,
                      rec.provenance.nfbench_version, rec.provenance.host, rec.provenance.started_utc, rec.created_utc,
                      std::string(toString(rec.status)), rec.provenance.uut_model, rec.provenance.uut_serial,
                      rec.provenance.operator_name);
  RowId id = 0;
  bool fresh = false;
  if (!ins.empty()) {
    id = ins[0][0].as<RowId>();
    fresh = true;
    int position = 0;
    for (const DeviceIdentity& d : rec.provenance.devices) {
      w.exec_prepared("device_insert", id, position++, bench, d.role, d.identity);
    }
    for (const CampaignUnit& u : rec.units) w.exec_prepared("unit_insert", id, u.unit, bench, u.serial, u.model);
  } else {
    const pqxx::row found = w.exec_prepared1("campaign_find", rec.uuid);
    id = found[0].as<RowId>();
    if (detail::toText(found[2]) != bench) {
      throw std::runtime_error("campaign " + rec.uuid + " is bench '" + detail::toText(found[2]) +
                               "''s in the lab store, but '" + bench + "''s here");
    }
    // The one column that changes after publishing: a campaign published while it ran.
    w.exec_prepared("campaign_status", id, std::string(toString(rec.status)));
  }
  w.commit();
  return {id, fresh};
}

std::size_t publishRaw(pqxx::work& w, const Store& local, RowId local_id, RowId lab_id, const std::string& bench,
                       PublishSummary& summary) {
  std::size_t bytes = 0;
  for (const RecordingChunk& ch : local.recordingChunks(local_id)) {
    const RecordingFormat& f = ch.format;
    w.exec_prepared("chunk_insert", lab_id, ch.chunk_index, bench, ch.first_seq, ch.sample_count, num(ch.t0_s),
                    num(f.sample_rate_hz), num(f.angle_lsb_rad), num(f.dv_lsb_m_s), num(f.table_angle_lsb_rad),
                    num(f.time_lsb_s), ch.encoding, static_cast<std::int64_t>(ch.crc32),
                    pqxx::binarystring(ch.data.data(), ch.data.size()));
    bytes += ch.data.size();
    ++summary.raw_chunks_new;
  }
  if (const std::optional<BusLog> log = local.busLog(local_id)) {
    w.exec_prepared("bus_log_insert", lab_id, bench, log->format,
                    pqxx::binarystring(log->data.data(), log->data.size()));
    bytes += log->data.size();
  }
  return bytes;
}

void publishSeries(pqxx::work& w, const Store& local, const FinishedTrial& t, RowId lab_id, const std::string& bench) {
  const std::vector<SeriesRow> series = local.trialSeries(t.row.id);
  std::vector<double> ts, heading, sigma;
  ts.reserve(series.size());
  heading.reserve(series.size());
  sigma.reserve(series.size());
  for (const SeriesRow& p : series) {
    ts.push_back(p.t_s);
    heading.push_back(p.heading_deg);
    sigma.push_back(p.sigma_deg);
  }
  if (!series.empty()) w.exec_prepared("series_insert", lab_id, bench, arrayOf(ts), arrayOf(heading), arrayOf(sigma));
}

void publishCampaignData(pqxx::connection& c, const Store& local, const CampaignRecord& rec, RowId lab_campaign,
                         const std::map<RowId, std::string>& uuids, PublishSummary& summary) {
  const std::string& bench = rec.provenance.bench_id;
  pqxx::work w(c);
  const std::vector<StoredEvent> events = local.events(rec.id);
  if (!events.empty()) {
    std::vector<std::int64_t> ids;
    std::vector<std::optional<std::string>> trial_uuids, times, kinds, messages, units;
    for (const StoredEvent& e : events) {
      ids.push_back(e.id);
      units.push_back(e.event.unit ? std::optional<std::string>(std::to_string(*e.event.unit)) : std::nullopt);
      trial_uuids.push_back(uuidOf(uuids, e.trial_id));
      times.emplace_back(e.event.time_utc);
      kinds.emplace_back(e.event.kind);
      messages.emplace_back(e.event.message);
    }
    const pqxx::result r = w.exec_prepared("events_insert", lab_campaign, bench, arrayOf(ids), arrayOf(trial_uuids),
                                           arrayOf(times), arrayOf(kinds), arrayOf(messages), arrayOf(units));
    summary.events_new += static_cast<int>(r.affected_rows());
  }
  for (const AllanCurveRecord& curve : local.allanCurves(rec.id)) {
    const pqxx::result r = w.exec_prepared("curve_insert", lab_campaign, curve.id, bench, uuidOf(uuids, curve.trial_id),
                                           curve.dataset, curve.unit);
    if (r.empty()) continue;
    ++summary.allan_curves_new;
    std::vector<std::int64_t> position, n;
    std::vector<double> tau, adev, lo, hi;
    for (const AllanPoint& p : curve.points) {
      position.push_back(static_cast<std::int64_t>(position.size()));
      tau.push_back(p.tau_s);
      adev.push_back(p.adev);
      lo.push_back(p.adev_lo);
      hi.push_back(p.adev_hi);
      n.push_back(p.n);
    }
    w.exec_prepared("points_insert", r[0][0].as<RowId>(), bench, arrayOf(position), arrayOf(tau), arrayOf(adev),
                    arrayOf(lo), arrayOf(hi), arrayOf(n));
  }
  for (const NoiseFitRecord& fit : local.noiseFits(rec.id)) {
    const pqxx::result r =
        w.exec_prepared("fit_insert", lab_campaign, fit.id, bench, uuidOf(uuids, fit.trial_id), fit.dataset);
    if (r.empty()) continue;
    ++summary.noise_fits_new;
    std::vector<std::int64_t> position;
    std::vector<std::optional<std::string>> term, unit;
    std::vector<double> value, lo, hi;
    for (const NoiseTermRecord& t : fit.terms) {
      position.push_back(static_cast<std::int64_t>(position.size()));
      term.emplace_back(t.term);
      value.push_back(t.value);
      lo.push_back(t.lo);
      hi.push_back(t.hi);
      unit.emplace_back(t.unit);
    }
    w.exec_prepared("terms_insert", r[0][0].as<RowId>(), bench, arrayOf(position), arrayOf(term), arrayOf(value),
                    arrayOf(lo), arrayOf(hi), arrayOf(unit));
  }
  w.commit();
}

}  // namespace

std::string describe(const PublishSummary& s, bool raw) {
  std::string out = "campaigns " + std::to_string(s.campaigns_new) + " new, " + std::to_string(s.campaigns_present) +
                    " already there; trials " + std::to_string(s.trials_new) + " new, " +
                    std::to_string(s.trials_present) + " already there; events " + std::to_string(s.events_new) +
                    " new; Allan curves " + std::to_string(s.allan_curves_new) + " new; noise fits " +
                    std::to_string(s.noise_fits_new) + " new";
  if (raw)
    out += "; raw chunks " + std::to_string(s.raw_chunks_new) + " new (" + std::to_string(s.bytes_sent) + " bytes)";
  if (s.skipped_unowned > 0)
    out += "; " + std::to_string(s.skipped_unowned) + " curves/fits of no campaign not published";
  return out;
}

PublishSummary publish(const Store& local, const std::string& conninfo, const PublishOptions& options) {
  if (local.readsMigratedCopy()) {
    // A copy migrated from before the global ids (schema 5) gives its rows new ones at every open,
    // and would publish the same campaign again each time: the lab store takes the file's own rows.
    throw StoreError(StoreErrorKind::kNeedsMigration,
                     "database '" + local.path() + "' has schema version " + std::to_string(local.schemaVersion()) +
                         "; publishing takes the file itself at version " + std::to_string(kSchemaVersion) +
                         ", not a migrated copy: migrate it first (nfbench db migrate)");
  }
  migrate(conninfo, options.network_timeout_s);
  auto conn = detail::connect(conninfo, options.network_timeout_s);
  PublishSummary summary;
  auto stop = [&] {
    if (options.cancelled && options.cancelled()) summary.cancelled = true;
    return summary.cancelled;
  };
  std::string step = "prepare the statements";
  try {
    prepareStatements(*conn);
    std::vector<CampaignRecord> selected;
    for (CampaignRecord& rec : local.campaigns()) {
      if (options.campaign_uuid.empty() || rec.uuid == options.campaign_uuid) selected.push_back(std::move(rec));
    }
    int campaign_index = -1;
    for (const CampaignRecord& rec : selected) {
      ++campaign_index;
      if (stop()) return summary;
      const std::string& bench = rec.provenance.bench_id;
      step = "publish campaign " + rec.uuid;
      const auto [lab_campaign, fresh] = publishCampaign(*conn, rec);
      ++(fresh ? summary.campaigns_new : summary.campaigns_present);

      std::map<std::string, RowId> present;  // trial uuid -> lab id
      std::set<RowId> with_raw;              // lab trial ids that have their recording
      {
        pqxx::work w(*conn);
        for (const pqxx::row& r : w.exec_prepared("trials_present", lab_campaign)) {
          present.emplace(r[0].c_str(), r[1].as<RowId>());
        }
        if (options.raw) {
          for (const pqxx::row& r : w.exec_prepared("raw_present", lab_campaign)) with_raw.insert(r[0].as<RowId>());
        }
        w.commit();
      }
      std::map<RowId, std::string> uuids;  // local trial id -> uuid
      for (const TrialRow& t : local.trials(rec.id)) uuids.emplace(t.id, t.uuid);

      // Originals come before the rows derived from them, so a derived row finds its original.
      const std::vector<FinishedTrial> finished = local.finishedTrials(rec.id, true);
      for (const FinishedTrial& ft : finished) uuids.emplace(ft.row.id, ft.row.uuid);
      std::size_t done = 0;
      for (const FinishedTrial& ft : finished) {
        // The campaign's events and curves are left for the next publish, which finds these trials.
        if (stop()) return summary;
        ++done;
        const TrialRow& row = ft.row;
        step = "publish trial " + row.uuid + " of campaign " + rec.uuid;
        if (options.step) options.step(campaign_index, static_cast<int>(selected.size()), done, finished.size());
        const auto known = present.find(row.uuid);
        const bool is_original = !row.derived_from_trial_id;
        if (known != present.end()) {
          ++summary.trials_present;
          if (options.raw && is_original && !with_raw.count(known->second) && !local.recordingChunks(row.id).empty()) {
            // Published before without --raw: its recording goes now, in its own transaction.
            pqxx::work w(*conn);
            summary.bytes_sent += publishRaw(w, local, row.id, known->second, bench, summary);
            w.commit();
          }
        } else {
          std::optional<RowId> derived_from;
          if (!is_original) {
            const auto orig = present.find(uuidOf(uuids, row.derived_from_trial_id).value_or(""));
            if (orig == present.end()) {
              throw std::runtime_error("its original, local trial " + std::to_string(*row.derived_from_trial_id) +
                                       ", is not in the lab store");
            }
            derived_from = orig->second;
          }
          const StoredResult& r = ft.result;
          const IntegrityCounters& ic = r.integrity;
          const TimingColumns& tc = r.timing;
          pqxx::work w(*conn);
          const pqxx::result ins = w.exec_prepared(
              "trial_insert", row.uuid, bench, lab_campaign, row.index, num(row.azimuth_deg), row.algorithm, row.repeat,
              row.attempts, derived_from, row.tuning_json, r.started_utc, r.finished_utc, num(r.duration_s),
              num(r.final_heading_deg), num(r.heading_sigma_deg), num(r.reference_heading_deg),
              std::string(toString(r.reference_source)), num(r.heading_error_deg), num(r.converge_time_s),
              num(r.predicted_sigma_deg), ic.frames, ic.samples, ic.dropped, ic.duplicated, ic.out_of_order,
              ic.crc_errors, ic.bad_dlc, ic.gaps, ic.bad_lines, num(ic.max_gap_s), num(ic.jitter_rms_s), r.gates_json,
              r.notes, tc.method.empty() ? std::nullopt : std::optional<std::string>(tc.method),
              num(tc.poll_rtt_median_ms), num(tc.poll_rtt_p99_ms), num(tc.poll_rtt_jitter_ms), tc.poll_spikes,
              num(tc.imu_clock_ppm), tc.imu_clock_resyncs, num(tc.angle_residual_deg), num(tc.timing_cost_deg),
              row.unit);
          if (ins.empty()) {
            // Another process published it since the list above was read.
            ++summary.trials_present;
            w.abort();
            continue;
          }
          const RowId lab_id = ins[0][0].as<RowId>();
          publishSeries(w, local, ft, lab_id, bench);
          std::size_t bytes = 0;
          if (options.raw && is_original) bytes = publishRaw(w, local, row.id, lab_id, bench, summary);
          w.commit();
          summary.bytes_sent += bytes;
          present.emplace(row.uuid, lab_id);
          ++summary.trials_new;
          if (options.progress) {
            options.progress("campaign " + rec.uuid + " (bench " + bench + "): trial " + std::to_string(done) + "/" +
                             std::to_string(finished.size()) + " published");
          }
        }
      }
      step = "publish the events, Allan curves and noise fits of campaign " + rec.uuid;
      publishCampaignData(*conn, local, rec, lab_campaign, uuids, summary);
    }
    if (options.campaign_uuid.empty()) {
      for (const AllanCurveRecord& c : local.allanCurves(std::nullopt)) summary.skipped_unowned += !c.campaign_id;
      for (const NoiseFitRecord& f : local.noiseFits(std::nullopt)) summary.skipped_unowned += !f.campaign_id;
    }
  } catch (const LabError&) {
    throw;
  } catch (const StoreError& e) {
    throw LabError("database '" + local.path() + "': " + step + ": " + e.what());
  } catch (const std::exception& e) {
    throw detail::labError(conninfo, step, e);
  }
  return summary;
}

}  // namespace nf::db::pg
