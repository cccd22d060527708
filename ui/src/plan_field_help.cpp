#include "plan_field_help.h"

#include <string>

#include "nf/ui/campaign_panel.h"

namespace nf::ui {

namespace {
// The help of every field the editor shows: the JSON path, what it means, what is allowed and the
// default, in the words of docs/campaign-plan.md "Fields" (keep the two together). The one place
// these texts live; the editor's tooltips and its labels' come from here.
const std::vector<PlanFieldHelp> kPlanFieldHelp = {
    {"campaign.name", "Campaign name, shown in reports. 1..200 characters; required."},
    {"campaign.azimuths_deg",
     "Table azimuths [deg], in plan order, comma-separated. 1..360 values in [0, 360), no two within 1e-6; required."},
    {"campaign.repeats", "Repeats of every azimuth × algorithm. Integer in [1, 1000]; default 1."},
    {"campaign.algorithms",
     "The algorithms to compare, in plan order: distinct names from fixed, two-position, continuous, continuous-ext; "
     "default all four."},
    {"campaign.durations.settle_s", "Wait after each move, before coarse alignment [s]. [0, 3600]; default 10."},
    {"campaign.durations.coarse_s", "Coarse (analytic) alignment [s]. [1, 3600]; default 60."},
    {"campaign.durations.fine_s", "Fine alignment, the Kalman filter [s]. [1, 86400]; default 600."},
    {"campaign.rotation_rate_deg_s",
     "Table rate for continuous and continuous-ext [deg/s]. [0.1, 360]; default 10. With continuous-ext the table "
     "must make a full turn within the fine alignment: 360 / rotation_rate_deg_s ≤ durations.fine_s."},
    {"campaign.two_position.flip_time_s",
     "Start of the 180° turn, counted from the start of fine alignment [s]. [0, 86400]; default 300. With "
     "two-position: flip_time_s + flip_duration_s < durations.fine_s."},
    {"campaign.two_position.flip_duration_s",
     "Time the turn may take from its command [s]. [0.1, 600]; default 18. A turn still under way after it fails "
     "the trial with a turntable failure."},
    {"campaign.order.mode",
     "Trial order: interleaved (default; at each azimuth every algorithm once, in rotated order, so drift is "
     "spread over all), shuffled (the same blocks in random order from the seed), sequential (algorithm-major; "
     "for debugging, not for comparisons)."},
    {"campaign.order.seed", "Seed of the shuffled order. Integer in [0, 2^64 − 1]; default 1; used by shuffled only."},
    {"campaign.max_attempts",
     "Attempts per trial before it is marked failed (1 = no retry). Integer in [1, 100]; default 3."},
    {"campaign.bench_id",
     "This bench's id in the lab store (a role name): 1..63 letters, digits, '-', '_' or '.'; empty: the host "
     "name."},
    {"campaign.publish_to",
     "The lab store the runner publishes each stored trial to, in the background: a libpq connection string "
     "without a password, a postgresql:// or postgres:// URI or keyword/value pairs (the password comes from "
     "~/.pgpass or PGPASSWORD); empty: no publishing."},
    {"campaign.limits.pass_deg",
     "Verdict pass if |heading error| ≤ pass_deg [deg]. (0, 180], with pass_deg ≤ marginal_deg; default fixed 2.0, "
     "two-position 1.0, continuous 0.2, continuous-ext 0.2."},
    {"campaign.limits.marginal_deg",
     "Verdict marginal if |heading error| ≤ marginal_deg [deg], fail above. (0, 180]; default fixed 3.0, "
     "two-position 1.5, continuous 0.3, continuous-ext 0.3."},
};

}  // namespace

const std::vector<PlanFieldHelp>& planFieldHelpTable() {
  return kPlanFieldHelp;
}

QString CampaignPanel::planFieldHelp(const std::string& path) {
  std::string key = path;
  // campaign.limits.<algorithm>.pass_deg: one text for every algorithm.
  const std::string limits = "campaign.limits.";
  if (key.rfind(limits, 0) == 0) {
    const auto dot = key.rfind('.');
    key = limits + key.substr(dot + 1);
  }
  for (const PlanFieldHelp& h : planFieldHelpTable()) {
    if (key == h.path) return QString::fromUtf8(h.path) + ": " + QString::fromUtf8(h.text);
  }
  return {};
}

}  // namespace nf::ui
