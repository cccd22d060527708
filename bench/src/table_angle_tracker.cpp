#include "nf/bench/table_angle_tracker.h"

#include <cmath>

#include "nf/estimation/rotation.h"

namespace nf::bench {

std::uint64_t TableAngleTracker::extendCounter(std::uint32_t counter) const {
  // The 32-bit counter wraps every 497 days at 100 Hz; take the 64-bit value nearest the stream.
  const std::uint64_t reference =
      pushed_any_ ? last_pushed_seq_ : (points_.empty() ? 0 : static_cast<std::uint64_t>(points_.back().at));
  const std::uint64_t high = reference & ~0xFFFFFFFFull;
  std::uint64_t best = high | counter;
  const auto distance = [&](std::uint64_t v) { return v > reference ? v - reference : reference - v; };
  if (high >= (1ull << 32) && distance((high - (1ull << 32)) | counter) < distance(best)) {
    best = (high - (1ull << 32)) | counter;
  }
  if (distance((high + (1ull << 32)) | counter) < distance(best)) best = (high + (1ull << 32)) | counter;
  return best;
}

void TableAngleTracker::addPoint(double at, double position) {
  // The same latch polled twice, or a stale reply older than what we hold: nothing new.
  if (!points_.empty() && at <= points_.back().at) return;
  Point p;
  p.at = at;
  // Unwrap against the previous point: valid while the table turns less than half a revolution
  // between polls (the bench polls at least every 0.5 s; the table's limit is 60 deg/s).
  p.angle = points_.empty() ? position : points_.back().angle + est::wrapPi(position - points_.back().angle);
  points_.push_back(p);
}

void TableAngleTracker::addLatch(std::uint32_t sync_counter, double position) {
  addPoint(static_cast<double>(extendCounter(sync_counter)), position);
}

void TableAngleTracker::addPoll(std::uint64_t last_read_seq, double position) {
  addPoint(static_cast<double>(last_read_seq), position);
}

void TableAngleTracker::addTimedPoll(double at, double position) {
  addPoint(at, position);
}

void TableAngleTracker::push(const est::ImuSample& sample) {
  pending_.push_back(sample);
  last_pushed_seq_ = sample.seq;
  pushed_any_ = true;
}

bool TableAngleTracker::pop(est::ImuSample& sample) {
  if (pending_.empty() || points_.empty()) return false;
  const est::ImuSample& front = pending_.front();
  const auto seq = static_cast<double>(front.seq);
  if (seq > points_.back().at) return false;  // wait for a later latch
  while (points_.size() >= 2 && points_[1].at <= seq) points_.pop_front();
  sample = front;
  if (seq <= points_.front().at) {
    // Before the first point: a trial starts with the table at rest, so the first point holds.
    sample.table_angle = points_.front().angle;
  } else {
    const Point& a = points_[0];
    const Point& b = points_[1];
    const double f = (seq - a.at) / (b.at - a.at);
    sample.table_angle = a.angle + f * (b.angle - a.angle);
  }
  pending_.pop_front();
  return true;
}

std::optional<std::uint64_t> TableAngleTracker::latestLatchSeq() const {
  if (points_.empty()) return std::nullopt;
  return static_cast<std::uint64_t>(std::floor(points_.back().at));
}

}  // namespace nf::bench
