#pragma once
// Private to the report: its SVG plots, and the text helpers report.cpp and report_svg.cpp share.
#include <string>
#include <vector>

#include "nf/bench/report.h"

namespace nf::bench::report_detail {

/// The azimuth as a label: the shortest form, as the plan wrote it ("45", "22.5").
std::string azimuthLabel(double az);
/// `s` as HTML text (element content or a quoted attribute).
std::string htmlText(const std::string& s);
std::string name(est::Algorithm a);

/// One algorithm's heading errors per trial against azimuth, with its ±RMS band.
std::string scatterSvg(const Report& report, est::Algorithm algorithm);
/// The Allan deviation curves, log-log, one colour per dataset.
std::string allanSvg(const std::vector<AllanCurveRow>& rows, const std::vector<std::string>& datasets);

}  // namespace nf::bench::report_detail
