// Events, Allan curves, noise fits and plots: each record type's reader and writer.
#include "store_internal.h"

namespace nf::db {

using namespace detail;  // the shared helpers of store_internal.h

// ---- events, Allan, noise fits, plots -----------------------------------------------------------
RowId Store::addEvent(RowId campaign_id, std::optional<RowId> trial_id, const EventRecord& event) {
  impl_->requireWritable("add an event");
  return impl_->guarded("add event", [&] {
    impl_->requireCampaign(campaign_id);
    insertEvent(impl_->db, campaign_id, trial_id, event);
    return impl_->db.getLastInsertRowid();
  });
}

std::vector<StoredEvent> Store::events(RowId campaign_id) const {
  return impl_->guarded("list events", [&] {
    // Time order, not insertion order: the desktop app stores an operator's lines (a signal's, a
    // quit's) after the run they caused ends, with their own earlier times.
    SQLite::Statement st(impl_->db, std::string("SELECT id, campaign_id, trial_id, time_utc, kind, message, severity, "
                                                "stop_detail, ") +
                                        kStopCauseColumns +
                                        ", unit FROM events WHERE campaign_id = ? ORDER BY time_utc, id");
    st.bind(1, static_cast<std::int64_t>(campaign_id));
    std::vector<StoredEvent> out;
    while (st.executeStep()) {
      const RowReader row(st, impl_->path, "events", rowIdAt(st, 0));
      EventRecord e;
      e.time_utc = text(st.getColumn(3));
      e.kind = text(st.getColumn(4));
      e.message = text(st.getColumn(5));
      const std::string severity = text(st.getColumn(6));
      const std::optional<EventSeverity> known = fromName(kEventSeverityNames, severity);
      if (!known) {
        throw StoreError(StoreErrorKind::kCorrupt, "database '" + impl_->path + "': events row " +
                                                       std::to_string(rowIdAt(st, 0)) + ": severity '" + severity +
                                                       "' is not one of: " + nameList(kEventSeverityNames));
      }
      e.severity = *known;
      e.cause = readStopCause(st, 8, impl_->path, "events", rowIdAt(st, 0));
      if (e.cause) e.cause->detail = text(st.getColumn(7));
      if (const std::optional<std::int64_t> unit = row.optInteger(8 + kStopCauseColumnCount)) {
        e.unit = static_cast<int>(*unit);
      }
      out.push_back({rowIdAt(st, 0), row.integer(1), row.optInteger(2), std::move(e)});
    }
    return out;
  });
}

RowId Store::storeAllanCurve(const AllanCurveRecord& curve) {
  impl_->requireWritable("store an Allan curve");
  for (std::size_t i = 0; i < curve.points.size(); ++i) {
    const AllanPoint& p = curve.points[i];
    if (!std::isfinite(p.tau_s) || !std::isfinite(p.adev) || !std::isfinite(p.adev_lo) || !std::isfinite(p.adev_hi)) {
      throw StoreError(StoreErrorKind::kInvalidArgument,
                       "Allan curve '" + curve.dataset + "' point " + std::to_string(i) + " is not finite");
    }
  }
  return impl_->guarded("store Allan curve", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(
        impl_->db,
        "INSERT INTO allan_curves (dataset, campaign_id, trial_id, unit, created_utc) VALUES (?, ?, ?, ?, ?)");
    st.bind(1, curve.dataset);
    bindOpt(st, 2, curve.campaign_id);
    bindOpt(st, 3, curve.trial_id);
    st.bind(4, curve.unit);
    st.bind(5, nowUtc());
    st.exec();
    const RowId id = impl_->db.getLastInsertRowid();
    SQLite::Statement pt(
        impl_->db, "INSERT INTO allan_points (curve_id, tau_s, adev, adev_lo, adev_hi, n) VALUES (?, ?, ?, ?, ?, ?)");
    for (const AllanPoint& p : curve.points) {
      pt.bind(1, static_cast<std::int64_t>(id));
      pt.bind(2, p.tau_s);
      pt.bind(3, p.adev);
      pt.bind(4, p.adev_lo);
      pt.bind(5, p.adev_hi);
      pt.bind(6, static_cast<std::int64_t>(p.n));
      pt.exec();
      pt.reset();
    }
    tx.commit();
    return id;
  });
}

std::vector<AllanCurveRecord> Store::allanCurves(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list Allan curves", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT id, dataset, campaign_id, trial_id, unit FROM allan_curves "
                         "WHERE ? IS NULL OR campaign_id = ? ORDER BY id");
    bindOpt(st, 1, campaign_id);
    bindOpt(st, 2, campaign_id);
    std::vector<std::pair<RowId, AllanCurveRecord>> curves;
    while (st.executeStep()) {
      const RowReader row(st, impl_->path, "allan_curves", rowIdAt(st, 0));
      AllanCurveRecord c;
      c.dataset = text(st.getColumn(1));
      c.campaign_id = row.optInteger(2);
      c.trial_id = row.optInteger(3);
      c.unit = text(st.getColumn(4));
      c.id = rowIdAt(st, 0);
      curves.emplace_back(c.id, std::move(c));
    }
    SQLite::Statement pt(impl_->db,
                         "SELECT tau_s, adev, adev_lo, adev_hi, n, rowid FROM allan_points WHERE curve_id = ? "
                         "ORDER BY tau_s");
    std::vector<AllanCurveRecord> out;
    for (auto& [id, c] : curves) {
      pt.bind(1, static_cast<std::int64_t>(id));
      while (pt.executeStep()) {
        const RowReader row(pt, impl_->path, "allan_points", rowIdAt(pt, 5));
        c.points.push_back({row.real(0), row.real(1), row.real(2), row.real(3), row.integer(4)});
      }
      pt.reset();
      out.push_back(std::move(c));
    }
    return out;
  });
}

RowId Store::storeNoiseFit(const NoiseFitRecord& fit) {
  impl_->requireWritable("store a noise fit");
  for (const auto& t : fit.terms) {
    if (!std::isfinite(t.value) || !std::isfinite(t.lo) || !std::isfinite(t.hi)) {
      throw StoreError(StoreErrorKind::kInvalidArgument,
                       "noise fit '" + fit.dataset + "' term '" + t.term + "' is not finite");
    }
  }
  return impl_->guarded("store noise fit", [&] {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(impl_->db,
                         "INSERT INTO noise_fits (dataset, campaign_id, trial_id, created_utc) VALUES (?, ?, ?, ?)");
    st.bind(1, fit.dataset);
    bindOpt(st, 2, fit.campaign_id);
    bindOpt(st, 3, fit.trial_id);
    st.bind(4, nowUtc());
    st.exec();
    const RowId id = impl_->db.getLastInsertRowid();
    SQLite::Statement tt(impl_->db,
                         "INSERT INTO noise_terms (fit_id, term, value, lo, hi, unit) VALUES (?, ?, ?, ?, ?, ?)");
    for (const auto& t : fit.terms) {
      tt.bind(1, static_cast<std::int64_t>(id));
      tt.bind(2, t.term);
      tt.bind(3, t.value);
      tt.bind(4, t.lo);
      tt.bind(5, t.hi);
      tt.bind(6, t.unit);
      tt.exec();
      tt.reset();
    }
    tx.commit();
    return id;
  });
}

std::vector<NoiseFitRecord> Store::noiseFits(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list noise fits", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT id, dataset, campaign_id, trial_id FROM noise_fits "
                         "WHERE ? IS NULL OR campaign_id = ? ORDER BY id");
    bindOpt(st, 1, campaign_id);
    bindOpt(st, 2, campaign_id);
    std::vector<std::pair<RowId, NoiseFitRecord>> fits;
    while (st.executeStep()) {
      const RowReader row(st, impl_->path, "noise_fits", rowIdAt(st, 0));
      NoiseFitRecord f;
      f.dataset = text(st.getColumn(1));
      f.campaign_id = row.optInteger(2);
      f.trial_id = row.optInteger(3);
      f.id = rowIdAt(st, 0);
      fits.emplace_back(f.id, std::move(f));
    }
    SQLite::Statement tt(impl_->db,
                         "SELECT term, value, lo, hi, unit, rowid FROM noise_terms WHERE fit_id = ? ORDER BY rowid");
    std::vector<NoiseFitRecord> out;
    for (auto& [id, f] : fits) {
      tt.bind(1, static_cast<std::int64_t>(id));
      while (tt.executeStep()) {
        const RowReader row(tt, impl_->path, "noise_terms", rowIdAt(tt, 5));
        f.terms.push_back({text(tt.getColumn(0)), row.real(1), row.real(2), row.real(3), text(tt.getColumn(4))});
      }
      tt.reset();
      out.push_back(std::move(f));
    }
    return out;
  });
}

RowId Store::storePlot(const PlotRecord& plot) {
  impl_->requireWritable("store a plot");
  if (plot.format != "png" && plot.format != "svg" && plot.format != "pdf") {
    throw StoreError(StoreErrorKind::kInvalidArgument, "plot format '" + plot.format + "' is not one of png, svg, pdf");
  }
  return impl_->guarded("store plot", [&] {
    SQLite::Statement st(
        impl_->db,
        "INSERT INTO plots (campaign_id, trial_id, kind, format, data, created_utc) VALUES (?, ?, ?, ?, ?, ?)");
    bindOpt(st, 1, plot.campaign_id);
    bindOpt(st, 2, plot.trial_id);
    st.bind(3, plot.kind);
    st.bind(4, plot.format);
    st.bindNoCopy(5, plot.data.data(), static_cast<int>(plot.data.size()));
    st.bind(6, nowUtc());
    st.exec();
    return impl_->db.getLastInsertRowid();
  });
}

std::vector<PlotRecord> Store::plots(std::optional<RowId> campaign_id) const {
  return impl_->guarded("list plots", [&] {
    SQLite::Statement st(impl_->db,
                         "SELECT id, campaign_id, trial_id, kind, format, data FROM plots "
                         "WHERE ? IS NULL OR campaign_id = ? ORDER BY id");
    bindOpt(st, 1, campaign_id);
    bindOpt(st, 2, campaign_id);
    std::vector<PlotRecord> out;
    while (st.executeStep()) {
      PlotRecord p;
      const RowReader row(st, impl_->path, "plots", rowIdAt(st, 0));
      p.id = rowIdAt(st, 0);
      p.campaign_id = row.optInteger(1);
      p.trial_id = row.optInteger(2);
      p.kind = text(st.getColumn(3));
      p.format = text(st.getColumn(4));
      p.data = blob(st.getColumn(5));
      out.push_back(std::move(p));
    }
    return out;
  });
}

}  // namespace nf::db
