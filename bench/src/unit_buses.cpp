#include "unit_buses.h"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "nf/hal/can/dbc.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/protocol.h"

namespace nf::bench::unit_detail {
namespace {

using hal::can::IoStatus;

canid_t shifted(canid_t id, std::uint32_t offset, bool up) {
  const bool extended = (id & CAN_EFF_FLAG) != 0;
  const canid_t mask = extended ? CAN_EFF_MASK : CAN_SFF_MASK;
  const canid_t value = id & mask;
  const canid_t moved = up ? value + offset : value - offset;
  return (id & ~mask) | (moved & mask);
}

bool passes(const std::vector<struct can_filter>& filters, canid_t id) {
  return std::any_of(filters.begin(), filters.end(),
                     [id](const can_filter& f) { return (id & f.can_mask) == (f.can_id & f.can_mask); });
}

}  // namespace

std::vector<struct can_filter> unitCanFilters(const hal::can::ImuProfile* profile, std::uint32_t id_offset) {
  std::vector<struct can_filter> filters;
  if (profile != nullptr) {
    filters = hal::can::profileCanFilters(*profile);
  } else {
    for (const canid_t id : {hal::can::kIdDthetaX, hal::can::kIdDthetaY, hal::can::kIdDthetaZ, hal::can::kIdDvX,
                             hal::can::kIdDvY, hal::can::kIdDvZ, hal::can::kIdStatus}) {
      filters.push_back({id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
    }
  }
  for (can_filter& f : filters) f.can_id = shifted(f.can_id, id_offset, true);
  return filters;
}

double framesPerSample(const hal::can::ImuProfile* profile, double sample_rate_hz) {
  const double status_per_sample = 1.0 / (hal::can::kStatusPeriodS * sample_rate_hz);
  if (profile == nullptr) return static_cast<double>(hal::can::kFramesPerSample) + status_per_sample;
  double frames = static_cast<double>(profile->messages.size());
  // A status message of its own goes out once per status period; one riding in a sample's
  // message is counted with it.
  if (profile->status && profile->status->sample_message < 0) frames += status_per_sample;
  return frames;
}

IoStatus OffsetFrameIo::readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) {
  const IoStatus s = inner_.readFrame(frame, rx_time_s, timeout_s);
  if (s == IoStatus::kFrame && (frame.can_id & CAN_ERR_FLAG) == 0) frame.can_id = shifted(frame.can_id, offset_, false);
  return s;
}

IoStatus OffsetFrameIo::readFdFrame(struct canfd_frame& frame, double& rx_time_s, double timeout_s) {
  const IoStatus s = inner_.readFdFrame(frame, rx_time_s, timeout_s);
  if (s == IoStatus::kFrame && (frame.can_id & CAN_ERR_FLAG) == 0) frame.can_id = shifted(frame.can_id, offset_, false);
  return s;
}

void OffsetFrameIo::writeFrames(const struct can_frame* frames, std::size_t count) {
  std::vector<struct can_frame> out(frames, frames + count);
  for (can_frame& f : out) f.can_id = shifted(f.can_id, offset_, true);
  inner_.writeFrames(out.data(), out.size());
}

void OffsetFrameIo::writeFdFrames(const struct canfd_frame* frames, std::size_t count) {
  std::vector<struct canfd_frame> out(frames, frames + count);
  for (canfd_frame& f : out) f.can_id = shifted(f.can_id, offset_, true);
  inner_.writeFdFrames(out.data(), out.size());
}

void LockedWriter::writeFrames(const struct can_frame* frames, std::size_t count) {
  const std::lock_guard<std::mutex> lock(mutex_);
  inner_.writeFrames(frames, count);
}

void LockedWriter::writeFdFrames(const struct canfd_frame* frames, std::size_t count) {
  const std::lock_guard<std::mutex> lock(mutex_);
  inner_.writeFdFrames(frames, count);
}

class BusDemux::View final : public hal::can::FrameIo {
 public:
  View(BusDemux& bus, std::size_t unit) : bus_(bus), unit_(unit) {}
  IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) override {
    while (true) {
      struct canfd_frame fd {};
      const IoStatus s = bus_.read(unit_, fd, rx_time_s, timeout_s);
      if (s != IoStatus::kFrame) return s;
      if (fd.len > CAN_MAX_DLEN) continue;  // an FD frame does not exist for a classic reader
      std::memset(&frame, 0, sizeof frame);
      frame.can_id = fd.can_id;
      frame.len = fd.len;
      std::memcpy(frame.data, fd.data, fd.len);
      return s;
    }
  }
  IoStatus readFdFrame(struct canfd_frame& frame, double& rx_time_s, double timeout_s) override {
    return bus_.read(unit_, frame, rx_time_s, timeout_s);
  }
  void writeFrame(const struct can_frame&) override {}
  void interrupt() override { bus_.interrupt(); }
  std::string describe() const override { return bus_.rx_.describe(); }
  std::uint64_t badInput() const override { return bus_.rx_.badInput(); }

 private:
  BusDemux& bus_;
  std::size_t unit_;
};

BusDemux::BusDemux(hal::can::FrameIo& rx, std::vector<std::vector<struct can_filter>> filters)
    : rx_(rx),
      filters_(std::move(filters)),
      queues_(filters_.size()),
      cvs_(filters_.size()),
      waiting_(filters_.size(), false) {
  for (std::size_t i = 0; i < filters_.size(); ++i) views_.push_back(std::make_unique<View>(*this, i));
}

BusDemux::~BusDemux() = default;

hal::can::FrameIo& BusDemux::view(std::size_t unit) {
  return *views_.at(unit);
}

void BusDemux::interrupt() {
  rx_.interrupt();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    ended_ = true;
    handOver();
  }
}

IoStatus BusDemux::read(std::size_t unit, struct canfd_frame& frame, double& rx_time_s, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  std::unique_lock<std::mutex> lock(mutex_);
  std::deque<Item>& mine = queues_[unit];
  while (true) {
    if (!mine.empty()) {
      frame = mine.front().frame;
      rx_time_s = mine.front().t;
      mine.pop_front();
      return IoStatus::kFrame;
    }
    if (ended_) return IoStatus::kEndOfStream;
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (timeout_s >= 0.0 && left <= 0.0) return IoStatus::kTimeout;
    if (reading_) {
      // Another unit reads the bus: it files this unit's frames and wakes it, or hands the
      // reading over when it has its own.
      waiting_[unit] = true;
      if (timeout_s < 0.0) {
        cvs_[unit].wait(lock);
      } else {
        cvs_[unit].wait_until(lock, deadline);
      }
      waiting_[unit] = false;
      continue;
    }
    // This unit reads the bus for everyone until a frame of its own comes, or its time is up.
    reading_ = true;
    IoStatus s = IoStatus::kTimeout;
    while (mine.empty() && !ended_) {
      const double remaining = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (timeout_s >= 0.0 && remaining <= 0.0) break;
      lock.unlock();
      Item item{};
      try {
        s = rx_.readFdFrame(item.frame, item.t, timeout_s < 0.0 ? 0.05 : std::min(remaining, 0.05));
      } catch (...) {
        lock.lock();
        reading_ = false;
        handOver();
        throw;
      }
      lock.lock();
      if (s == IoStatus::kEndOfStream) ended_ = true;
      if (s != IoStatus::kFrame || (item.frame.can_id & CAN_ERR_FLAG) != 0) continue;
      for (std::size_t u = 0; u < filters_.size(); ++u) {
        if (!passes(filters_[u], item.frame.can_id)) continue;
        queues_[u].push_back(item);
        if (u != unit && waiting_[u]) cvs_[u].notify_one();
        break;
      }
    }
    reading_ = false;
    handOver();
  }
}

void BusDemux::handOver() {
  // Under the lock: wake every unit that waits (its frames may have come meanwhile; one of those
  // without becomes the next reader).
  for (std::size_t u = 0; u < waiting_.size(); ++u) {
    if (waiting_[u]) cvs_[u].notify_one();
  }
}

}  // namespace nf::bench::unit_detail
