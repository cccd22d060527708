// The report's SVG plots (the heading-error scatter per algorithm, the Allan deviation of the
// equivalent east gyro), drawn by hand: an HTML report must stand alone, without scripts or a
// plotting library on the reader's machine.
#include "report_svg.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "nf/estimation/algorithm.h"

namespace nf::bench::report_detail {
namespace {

// One colour per algorithm, fixed by the algorithm (not by position) so reports compare.
const char* colourOf(est::Algorithm a) {
  switch (a) {
    case est::Algorithm::kFixed:
      return "#1f77b4";
    case est::Algorithm::kTwoPosition:
      return "#ff7f0e";
    case est::Algorithm::kContinuous:
      return "#2ca02c";
    case est::Algorithm::kContinuousExt:
      return "#d62728";
  }
  return "#7f7f7f";
}

// A "nice" axis limit: 1, 2 or 5 × 10^k at or above v.
double niceCeil(double v) {
  if (!(v > 0.0) || !std::isfinite(v)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= v) return m * p;
  }
  return 10.0 * p;
}

std::string svgNumber(double v) {
  return fmt::format("{:.2f}", v);
}

}  // namespace

// One panel per algorithm, each with its own symmetric axis: on a shared axis the fixed-position
// errors would flatten the rotating algorithms' (ten times smaller) to a line.
std::string scatterSvg(const Report& report, est::Algorithm algorithm) {
  const double width = 640, height = 220, left = 70, right = 20, top = 24, bottom = 40;
  const double plot_w = width - left - right, plot_h = height - top - bottom;
  double max_abs = 0.0;
  for (const TrialOutcome& t : report.trials) {
    if (t.algorithm == algorithm && t.status == OutcomeStatus::kCompleted && std::isfinite(t.heading_error_deg)) {
      max_abs = std::max(max_abs, std::abs(t.heading_error_deg));
    }
  }
  const ReportRow* all = findRow(report, algorithm, std::nullopt);
  const double rms = all && std::isfinite(all->rms_deg) ? all->rms_deg : 0.0;
  const double y_max = niceCeil(std::max(max_abs, rms));
  const auto x_of = [&](double az) { return left + plot_w * az / 360.0; };
  const auto y_of = [&](double e) { return top + plot_h * (0.5 - 0.5 * e / y_max); };
  const char* colour = colourOf(algorithm);

  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 "
    << width << " " << height << "\" role=\"img\" aria-label=\""
    << htmlText("heading error against azimuth, " + name(algorithm)) << "\">\n";
  s << "<text x=\"" << left << "\" y=\"16\" font-weight=\"bold\">" << htmlText(name(algorithm)) << "</text>\n";
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << plot_w << "\" height=\"" << plot_h
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (int k = 0; k <= 6; ++k) {
    const double az = 60.0 * k;
    s << "<line x1=\"" << svgNumber(x_of(az)) << "\" y1=\"" << top << "\" x2=\"" << svgNumber(x_of(az)) << "\" y2=\""
      << top + plot_h << "\" stroke=\"#ddd\"/>";
    s << "<text x=\"" << svgNumber(x_of(az)) << "\" y=\"" << top + plot_h + 16 << "\" text-anchor=\"middle\">" << az
      << "</text>\n";
  }
  for (int k = -2; k <= 2; ++k) {
    const double e = y_max * k / 2.0;
    s << "<line x1=\"" << left << "\" y1=\"" << svgNumber(y_of(e)) << "\" x2=\"" << left + plot_w << "\" y2=\""
      << svgNumber(y_of(e)) << "\" stroke=\"" << (k == 0 ? "#888" : "#ddd") << "\"/>";
    s << "<text x=\"" << left - 6 << "\" y=\"" << svgNumber(y_of(e) + 4) << "\" text-anchor=\"end\">"
      << fmt::format("{:g}", e) << "</text>\n";
  }
  if (rms > 0.0) {
    for (double e : {rms, -rms}) {
      s << "<line x1=\"" << left << "\" y1=\"" << svgNumber(y_of(e)) << "\" x2=\"" << left + plot_w << "\" y2=\""
        << svgNumber(y_of(e)) << "\" stroke=\"" << colour << "\" stroke-dasharray=\"5 4\"/>\n";
    }
    s << "<text x=\"" << left + plot_w << "\" y=\"16\" text-anchor=\"end\">dashed: \u00b1RMS "
      << fmt::format("{:.4f}", rms) << " deg</text>\n";
  }
  s << "<text x=\"" << left + plot_w / 2 << "\" y=\"" << height - 6
    << "\" text-anchor=\"middle\">azimuth [deg]</text>\n";
  s << "<text x=\"16\" y=\"" << top + plot_h / 2 << "\" text-anchor=\"middle\" transform=\"rotate(-90 16 "
    << top + plot_h / 2 << ")\">error [deg]</text>\n";
  for (const TrialOutcome& t : report.trials) {
    if (t.algorithm != algorithm || t.status != OutcomeStatus::kCompleted || !std::isfinite(t.heading_error_deg))
      continue;
    // The tooltip wraps the point (not inside it): some SVG renderers skip shapes with children.
    s << "<g><title>"
      << htmlText(name(algorithm) + " at " + azimuthLabel(t.azimuth_deg) + " deg, repeat " + std::to_string(t.repeat) +
                  ": " + fmt::format("{:.4f}", t.heading_error_deg) + " deg")
      << "</title><circle cx=\"" << svgNumber(x_of(t.azimuth_deg)) << "\" cy=\"" << svgNumber(y_of(t.heading_error_deg))
      << "\" r=\"3\" fill=\"" << colour << "\"/></g>\n";
  }
  s << "</svg>\n";
  return s.str();
}

std::string allanSvg(const std::vector<AllanCurveRow>& rows, const std::vector<std::string>& datasets) {
  // The legend goes under the plot, one line per dataset: names like "east-gyro before
  // compensation" do not fit beside it.
  const double width = 640, left = 70, right = 20, top = 20, bottom = 45, plot_h = 335;
  const double height = top + plot_h + bottom + 18.0 * static_cast<double>(datasets.size()) + 6.0;
  const double plot_w = width - left - right;
  double lt_min = 1e300, lt_max = -1e300, ly_min = 1e300, ly_max = -1e300;
  for (const AllanCurveRow& r : rows) {
    if (!(r.tau_s > 0.0) || !(r.adev > 0.0)) continue;
    lt_min = std::min(lt_min, std::log10(r.tau_s));
    lt_max = std::max(lt_max, std::log10(r.tau_s));
    for (double v : {r.adev, r.lo, r.hi}) {
      if (v > 0.0) {
        ly_min = std::min(ly_min, std::log10(v));
        ly_max = std::max(ly_max, std::log10(v));
      }
    }
  }
  if (lt_min > lt_max) return "<p>No positive Allan deviation values to plot.</p>\n";
  lt_min = std::floor(lt_min);
  lt_max = std::max(std::ceil(lt_max), lt_min + 1.0);
  ly_min = std::floor(ly_min);
  ly_max = std::max(std::ceil(ly_max), ly_min + 1.0);
  const auto x_of = [&](double tau) { return left + plot_w * (std::log10(tau) - lt_min) / (lt_max - lt_min); };
  const auto y_of = [&](double v) { return top + plot_h * (1.0 - (std::log10(v) - ly_min) / (ly_max - ly_min)); };

  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 "
    << width << " " << height << "\" role=\"img\" aria-label=\"Allan deviation\">\n";
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << plot_w << "\" height=\"" << plot_h
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (double d = lt_min; d <= lt_max + 0.5; d += 1.0) {
    const double x = left + plot_w * (d - lt_min) / (lt_max - lt_min);
    s << "<line x1=\"" << svgNumber(x) << "\" y1=\"" << top << "\" x2=\"" << svgNumber(x) << "\" y2=\"" << top + plot_h
      << "\" stroke=\"#ddd\"/><text x=\"" << svgNumber(x) << "\" y=\"" << top + plot_h + 16
      << "\" text-anchor=\"middle\">1e" << fmt::format("{:g}", d) << "</text>\n";
  }
  for (double d = ly_min; d <= ly_max + 0.5; d += 1.0) {
    const double y = top + plot_h * (1.0 - (d - ly_min) / (ly_max - ly_min));
    s << "<line x1=\"" << left << "\" y1=\"" << svgNumber(y) << "\" x2=\"" << left + plot_w << "\" y2=\""
      << svgNumber(y) << "\" stroke=\"#ddd\"/><text x=\"" << left - 6 << "\" y=\"" << svgNumber(y + 4)
      << "\" text-anchor=\"end\">1e" << fmt::format("{:g}", d) << "</text>\n";
  }
  s << "<text x=\"" << left + plot_w / 2 << "\" y=\"" << top + plot_h + bottom - 8
    << "\" text-anchor=\"middle\">τ [s]</text>\n";
  s << "<text x=\"16\" y=\"" << top + plot_h / 2 << "\" text-anchor=\"middle\" transform=\"rotate(-90 16 "
    << top + plot_h / 2 << ")\">Allan deviation [deg/h]</text>\n";
  static constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"};
  for (std::size_t i = 0; i < datasets.size(); ++i) {
    const char* colour = kPalette[i % (sizeof kPalette / sizeof kPalette[0])];
    std::string line, lo, hi;
    for (const AllanCurveRow& r : rows) {
      if (r.dataset != datasets[i] || !(r.tau_s > 0.0) || !(r.adev > 0.0)) continue;
      line += svgNumber(x_of(r.tau_s)) + "," + svgNumber(y_of(r.adev)) + " ";
      if (r.lo > 0.0) lo += svgNumber(x_of(r.tau_s)) + "," + svgNumber(y_of(r.lo)) + " ";
      if (r.hi > 0.0) hi += svgNumber(x_of(r.tau_s)) + "," + svgNumber(y_of(r.hi)) + " ";
    }
    s << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\" points=\"" << line << "\"/>\n";
    for (const std::string* bound : {&lo, &hi}) {
      if (!bound->empty()) {
        s << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-dasharray=\"4 3\" points=\"" << *bound
          << "\"/>\n";
      }
    }
    const double ly = top + plot_h + bottom + 14 + 18 * static_cast<double>(i);
    s << "<line x1=\"" << left << "\" y1=\"" << ly - 4 << "\" x2=\"" << left + 18 << "\" y2=\"" << ly - 4
      << "\" stroke=\"" << colour << "\" stroke-width=\"2\"/><text x=\"" << left + 24 << "\" y=\"" << ly << "\">"
      << htmlText(datasets[i]) << " (dashed: confidence bounds)</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace nf::bench::report_detail
