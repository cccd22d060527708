#include "nf/bench/lab_report.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

#include "nf/bench/output_text.h"

namespace nf::bench {
namespace {

std::string cell(double v) {
  if (!std::isfinite(v)) return "\u2014";
  return fmt::format("{:.3f}", v);
}

std::string campaignPrefix(const db::CampaignRecord& c) {
  return csvField(c.provenance.bench_id) + "," + csvField(c.uuid) + "," + csvField(c.provenance.started_utc) + ",";
}

bool digits(const std::string& s, std::size_t from, std::size_t n) {
  if (s.size() < from + n) return false;
  for (std::size_t i = from; i < from + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
  }
  return true;
}

// Units by serial, each unit's reports in time order (the selection's order is kept).
std::map<std::string, std::vector<const CampaignReport*>> byUnit(const std::vector<CampaignReport>& reports) {
  std::map<std::string, std::vector<const CampaignReport*>> out;
  for (const CampaignReport& r : reports) out[r.campaign.provenance.uut_serial].push_back(&r);
  return out;
}

}  // namespace

void checkSince(const std::string& since, const std::string& option) {
  // Started times are stored as ISO-8601 UTC text, so "at or after" is a text comparison once the
  // value has that shape.
  bool ok = digits(since, 0, 4) && since.size() >= 10 && since[4] == '-' && digits(since, 5, 2) && since[7] == '-' &&
            digits(since, 8, 2);
  if (ok && since.size() > 10) {
    ok = since[10] == 'T' && digits(since, 11, 2) && since.size() >= 16 && since[13] == ':' && digits(since, 14, 2);
    if (ok) {
      const std::string rest = since.substr(16);
      ok = rest.empty() || rest == "Z" || (rest.size() >= 3 && rest[0] == ':' && digits(rest, 1, 2));
    }
  }
  if (!ok) {
    throw std::runtime_error(option + " '" + since + "' is not a date YYYY-MM-DD or a UTC time YYYY-MM-DDTHH:MM[:SS]");
  }
}

std::vector<db::CampaignRecord> selectCampaigns(const db::ResultSource& source, const CampaignSelection& selection) {
  std::vector<db::CampaignRecord> out;
  for (db::CampaignRecord& c : source.campaigns()) {
    if (!selection.bench_id.empty() && c.provenance.bench_id != selection.bench_id) continue;
    // A multi-unit campaign is the unit's when one of its units has the serial.
    const bool has_unit = c.provenance.uut_serial == selection.uut_serial ||
                          std::any_of(c.units.begin(), c.units.end(),
                                      [&](const db::CampaignUnit& u) { return u.serial == selection.uut_serial; });
    if (!selection.uut_serial.empty() && !has_unit) continue;
    if (!selection.since.empty() && c.provenance.started_utc < selection.since) continue;
    out.push_back(std::move(c));
  }
  std::stable_sort(out.begin(), out.end(), [](const db::CampaignRecord& a, const db::CampaignRecord& b) {
    if (a.provenance.started_utc != b.provenance.started_utc)
      return a.provenance.started_utc < b.provenance.started_utc;
    return a.uuid < b.uuid;
  });
  return out;
}

std::vector<CampaignReport> loadLabReport(const db::ResultSource& source, const CampaignSelection& selection) {
  std::vector<CampaignReport> out;
  for (db::CampaignRecord& c : selectCampaigns(source, selection)) {
    // Row ids are each store's own: a trial is named by its global id, the same in every store.
    std::map<std::string, std::string> uuid_of;
    for (const db::TrialRow& t : source.trials(c.id)) uuid_of[std::to_string(t.id)] = t.uuid;
    const auto add = [&](db::CampaignRecord campaign, StoredReport stored) {
      for (TrialOutcome& o : stored.report.trials) {
        const auto it = uuid_of.find(o.trial_id);
        if (it != uuid_of.end() && !it->second.empty()) o.trial_id = it->second;
      }
      out.push_back({std::move(campaign), std::move(stored)});
    };
    if (c.units.empty()) {
      StoredReport stored = loadStoredReport(source, c.id);
      add(std::move(c), std::move(stored));
      continue;
    }
    // A multi-unit campaign is one campaign report per unit (the selected unit's alone), each
    // with its unit as the unit under test, so a unit's history reads the same whichever table
    // it was on.
    for (const db::CampaignUnit& u : c.units) {
      if (!selection.uut_serial.empty() && u.serial != selection.uut_serial) continue;
      db::CampaignRecord mine = c;
      mine.provenance.uut_serial = u.serial;
      mine.provenance.uut_model = u.model;
      add(std::move(mine), loadStoredReport(source, c.id, u.unit));
    }
  }
  return out;
}

std::string formatLabCsv(const std::vector<CampaignReport>& reports) {
  if (reports.empty()) return "";
  std::string out = "bench_id,campaign,started_utc," + csvSummaryHeader() + "\n";
  for (const CampaignReport& r : reports) {
    for (const std::string& row : csvSummaryRows(r.stored.report)) out += campaignPrefix(r.campaign) + row + "\n";
  }
  return out;
}

std::string formatLabMarkdown(const std::vector<CampaignReport>& reports) {
  std::string out;
  for (const CampaignReport& r : reports) {
    out += "## Bench " + markdownText(r.campaign.provenance.bench_id) + ", campaign " + markdownText(r.campaign.uuid) +
           " (started " + markdownText(r.campaign.provenance.started_utc) + ")\n\n";
    out += formatMarkdown(r.stored.report) + "\n";
  }
  return out;
}

std::string formatHistoryCsv(const std::vector<CampaignReport>& reports) {
  std::string out =
      "uut_serial,uut_model,bench_id,campaign,started_utc,algorithm,n,rms_deg,rms_lo_deg,rms_hi_deg,"
      "predicted_sigma_deg\n";
  for (const auto& [serial, list] : byUnit(reports)) {
    for (const CampaignReport* r : list) {
      for (est::Algorithm a : r->stored.report.algorithms) {
        const ReportRow* row = findRow(r->stored.report, a, std::nullopt);
        if (!row) continue;
        out += csvField(serial) + "," + csvField(r->campaign.provenance.uut_model) + "," + campaignPrefix(r->campaign) +
               std::string(est::algorithmName(a)) + "," + std::to_string(row->n) + "," + csvNumber(row->rms_deg) + "," +
               csvNumber(row->rms_lo_deg) + "," + csvNumber(row->rms_hi_deg) + "," +
               csvNumber(row->predicted_sigma_deg) + "\n";
      }
    }
  }
  return out;
}

std::string formatHistoryMarkdown(const std::vector<CampaignReport>& reports) {
  std::string out;
  for (const auto& [serial, list] : byUnit(reports)) {
    const std::string model = list.front()->campaign.provenance.uut_model;
    out += "## Unit " + (serial.empty() ? std::string("(no serial given)") : markdownText(serial)) +
           (model.empty() ? std::string() : " (" + markdownText(model) + ")") + "\n\n";
    out +=
        "| started (UTC) | bench | campaign | algorithm | n | RMS [deg] | 95 % interval [deg] | predicted σ [deg] |\n";
    out += "|---|---|---|---|---:|---:|---|---:|\n";
    for (const CampaignReport* r : list) {
      for (est::Algorithm a : r->stored.report.algorithms) {
        const ReportRow* row = findRow(r->stored.report, a, std::nullopt);
        if (!row) continue;
        out += "| " + markdownText(r->campaign.provenance.started_utc) + " | " +
               markdownText(r->campaign.provenance.bench_id) + " | " + markdownText(r->campaign.uuid.substr(0, 8)) +
               " | " + std::string(est::algorithmName(a)) + " | " + std::to_string(row->n) + " | " +
               cell(row->rms_deg) + " | [" + cell(row->rms_lo_deg) + ", " + cell(row->rms_hi_deg) + "] | " +
               cell(row->predicted_sigma_deg) + " |\n";
      }
    }
    out += "\n";
  }
  return out;
}

}  // namespace nf::bench
