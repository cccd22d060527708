#include "nf/bench/imu_clock.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace nf::bench {
namespace {
// Before the line spans this much counter time, its slope is too uncertain to call a sample early.
constexpr double kMinSpanForJumpS = 1.0;
}  // namespace

ImuClockEstimator::ImuClockEstimator(double sample_rate, double jump_s, double jump_span_s)
    : rate_(sample_rate), jump_s_(jump_s), jump_span_s_(jump_span_s) {
  if (!(sample_rate > 0.0) || !std::isfinite(sample_rate)) {
    throw std::invalid_argument("ImuClockEstimator: sample_rate must be > 0");
  }
}

void ImuClockEstimator::restart(std::uint64_t seq, double host_t) {
  origin_seq_ = seq;
  origin_host_ = host_t;
  hull_.clear();
  sum_x_ = 0.0;
  n_ = 0;
  late_since_x_ = -1.0;
}

ImuClockEstimator::Line ImuClockEstimator::line() const {
  Line l;
  if (hull_.empty()) return l;
  if (hull_.size() == 1) {
    l.a = hull_.front().y;
    return l;
  }
  // The edge of the lower hull over the mean counter time: the supporting line there is the one
  // under all points with the least summed distance to them.
  const double mean_x = sum_x_ / static_cast<double>(n_);
  auto it = std::upper_bound(hull_.begin(), hull_.end(), mean_x, [](double x, const Point& p) { return x < p.x; });
  std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - hull_.begin()));
  i = std::min(i, hull_.size() - 1);
  const Point& p = hull_[i - 1];
  const Point& q = hull_[i];
  l.b = (q.y - p.y) / (q.x - p.x);
  l.a = p.y - l.b * p.x;
  return l;
}

std::optional<std::string> ImuClockEstimator::add(std::uint64_t seq, double host_t) {
  if (!std::isfinite(host_t)) return std::nullopt;
  if (hull_.empty()) {
    restart(seq, host_t);
    last_seq_ = seq;
    hull_.push_back({0.0, 0.0});
    sum_x_ = 0.0;
    n_ = 1;
    return std::nullopt;
  }
  std::optional<std::string> event;
  if (seq <= last_seq_) {
    event = fmt::format("IMU clock resync: the sample counter went back from {} to {}", last_seq_, seq);
  } else {
    const double x = static_cast<double>(seq - origin_seq_) / rate_;
    const double y = host_t - origin_host_ - x;
    if (n_ >= 2 && spanS() >= kMinSpanForJumpS) {
      const Line l = line();
      const double r = y - (l.a + l.b * x);
      if (r < -jump_s_) {
        event =
            fmt::format("IMU clock resync: sample {} arrived {:.1f} ms before the IMU's clock allows", seq, -r * 1e3);
      } else if (r > jump_s_) {
        if (late_since_x_ < 0.0) late_since_x_ = x;
        if (x - late_since_x_ >= jump_span_s_) {
          event = fmt::format(
              "IMU clock resync: every sample for {:.1f} s arrived at least {:.0f} ms late (by {:.1f} "
              "ms at sample {})",
              x - late_since_x_, jump_s_ * 1e3, r * 1e3, seq);
        }
      } else {
        late_since_x_ = -1.0;
      }
    }
    if (!event) {
      last_seq_ = seq;
      const Point pt{x, y};
      const auto cross = [](const Point& a, const Point& b, const Point& c) {
        return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
      };
      while (hull_.size() >= 2 && cross(hull_[hull_.size() - 2], hull_.back(), pt) <= 0.0) hull_.pop_back();
      hull_.push_back(pt);
      sum_x_ += x;
      ++n_;
      return std::nullopt;
    }
  }
  ++resyncs_;
  restart(seq, host_t);
  last_seq_ = seq;
  hull_.push_back({0.0, 0.0});
  n_ = 1;
  return event;
}

double ImuClockEstimator::hostTimeOf(double seq) const {
  const Line l = line();
  const double x = (seq - static_cast<double>(origin_seq_)) / rate_;
  return origin_host_ + x + l.a + l.b * x;
}

double ImuClockEstimator::seqAt(double host_t) const {
  const Line l = line();
  // host − origin = x (1 + b) + a
  const double x = (host_t - origin_host_ - l.a) / (1.0 + l.b);
  return static_cast<double>(origin_seq_) + x * rate_;
}

double ImuClockEstimator::rateError() const {
  return 1.0 / (1.0 + line().b) - 1.0;
}

double ImuClockEstimator::spanS() const {
  return hull_.empty() ? 0.0 : hull_.back().x;
}

}  // namespace nf::bench
