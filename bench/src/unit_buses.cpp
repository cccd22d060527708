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

class BusRouter::Sender final : public hal::can::FrameIo {
 public:
  explicit Sender(BusRouter& bus) : bus_(bus) {}
  IoStatus readFrame(struct can_frame&, double&, double) override { return IoStatus::kEndOfStream; }
  void writeFrame(const struct can_frame& frame) override { writeFrames(&frame, 1); }
  void writeFrames(const struct can_frame* frames, std::size_t count) override {
    std::vector<struct canfd_frame> fd(count);
    for (std::size_t i = 0; i < count; ++i) {
      std::memset(&fd[i], 0, sizeof fd[i]);
      fd[i].can_id = frames[i].can_id;
      fd[i].len = frames[i].len;
      std::memcpy(fd[i].data, frames[i].data, frames[i].len);
    }
    bus_.route(fd.data(), count, false);
  }
  void writeFdFrames(const struct canfd_frame* frames, std::size_t count) override { bus_.route(frames, count, true); }
  void interrupt() override { bus_.interrupt(); }
  std::string describe() const override { return "simulated shared CAN bus"; }

 private:
  BusRouter& bus_;
};

BusRouter::BusRouter(std::vector<hal::can::FrameIo*> receivers, std::vector<std::vector<struct can_filter>> filters)
    : receivers_(std::move(receivers)), filters_(std::move(filters)), sender_(std::make_unique<Sender>(*this)) {
  for (std::size_t i = 0; i < receivers_.size(); ++i) locks_.push_back(std::make_unique<std::mutex>());
}

BusRouter::~BusRouter() = default;

hal::can::FrameIo& BusRouter::sender() {
  return *sender_;
}

void BusRouter::interrupt() {
  for (hal::can::FrameIo* r : receivers_) r->interrupt();
}

void BusRouter::route(const struct canfd_frame* frames, std::size_t count, bool fd) {
  // A batch is one emulator's, so its frames mostly go to one receiver: write runs of them at once.
  std::size_t begin = 0;
  while (begin < count) {
    std::size_t to = filters_.size();
    for (std::size_t u = 0; u < filters_.size(); ++u) {
      if (passes(filters_[u], frames[begin].can_id)) {
        to = u;
        break;
      }
    }
    std::size_t end = begin + 1;
    while (end < count) {
      std::size_t next = filters_.size();
      for (std::size_t u = 0; u < filters_.size(); ++u) {
        if (passes(filters_[u], frames[end].can_id)) {
          next = u;
          break;
        }
      }
      if (next != to) break;
      ++end;
    }
    if (to < filters_.size()) {
      const std::lock_guard<std::mutex> lock(*locks_[to]);
      if (fd) {
        receivers_[to]->writeFdFrames(frames + begin, end - begin);
      } else {
        std::vector<struct can_frame> classic(end - begin);
        for (std::size_t i = begin; i < end; ++i) {
          std::memset(&classic[i - begin], 0, sizeof classic[i - begin]);
          classic[i - begin].can_id = frames[i].can_id;
          classic[i - begin].len = frames[i].len;
          std::memcpy(classic[i - begin].data, frames[i].data, frames[i].len);
        }
        receivers_[to]->writeFrames(classic.data(), classic.size());
      }
    }
    begin = end;
  }
}

}  // namespace nf::bench::unit_detail
