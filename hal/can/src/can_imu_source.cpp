#include "nf/hal/can/can_imu_source.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "nf/hal/hal_error.h"

namespace nf::hal::can {

namespace {
double checkedRate(double rate) {
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    throw HalError(HalErrorKind::kConfig, "CAN IMU sample_rate must be > 0 Hz, got " + std::to_string(rate));
  }
  return rate;
}
// A frame's receive time (the kernel's SO_TIMESTAMP, or the wall clock after the read: both
// CLOCK_REALTIME) on the monotonic host clock, through its age now. A log's times are not the
// host's: a frame "received" more than a minute ago is a replay, with no host time.
double hostTimeOf(double rx_wall_s) {
  constexpr double kLiveAgeLimitS = 60.0;
  const double age = wallTimeNow() - rx_wall_s;
  if (!(std::abs(age) < kLiveAgeLimitS)) return std::numeric_limits<double>::quiet_NaN();
  return monotonicNow() - age;
}

}  // namespace

CanImuSource::CanImuSource(FrameIo& io, double sample_rate, unsigned reorder_depth)
    : io_(&io),
      rate_(checkedRate(sample_rate)),
      decoder_(std::make_unique<SampleAssembler>(sample_rate, reorder_depth)) {}

CanImuSource::CanImuSource(std::unique_ptr<FrameIo> io, double sample_rate, unsigned reorder_depth)
    : owned_(std::move(io)),
      io_(owned_.get()),
      rate_(checkedRate(sample_rate)),
      decoder_(std::make_unique<SampleAssembler>(sample_rate, reorder_depth)) {}

CanImuSource::CanImuSource(FrameIo& io, std::unique_ptr<FrameDecoder> decoder, double sample_rate)
    : io_(&io), rate_(checkedRate(sample_rate)), decoder_(std::move(decoder)), fd_(decoder_->needsCanFd()) {}

CanImuSource::CanImuSource(std::unique_ptr<FrameIo> io, std::unique_ptr<FrameDecoder> decoder, double sample_rate)
    : owned_(std::move(io)),
      io_(owned_.get()),
      rate_(checkedRate(sample_rate)),
      decoder_(std::move(decoder)),
      fd_(decoder_->needsCanFd()) {}

ReadStatus CanImuSource::read(est::ImuSample& sample, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const bool forever = timeout_s < 0;
  // Frames already queued are taken with a zero timeout, which needs no clock; the deadline is
  // set the first time a read may wait. Reading the clock for every frame cost about 7 % of the
  // consumer thread's CPU in a simulated campaign (six frames per sample, two clock reads each).
  std::optional<Clock::time_point> deadline;
  // Frames keep coming past the deadline only while they are already queued; a bus carrying
  // frames but no complete sample (all foreign or corrupt) still times out after this many.
  constexpr int kFramesPastDeadline = 64;
  // A queue that never runs dry (a flood of foreign frames) still looks at the clock this often.
  constexpr int kQueuedReadsPerClockCheck = 64;
  int past_deadline = 0;
  int queued_reads = 0;
  bool take_queued = true;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (auto s = decoder_->pop()) {
        sample = *s;
        sample.host_t = hostTimeOf(last_rx_);
        return ReadStatus::kSample;
      }
    }
    if (ended_) return ReadStatus::kEndOfStream;
    if (take_queued && ++queued_reads > kQueuedReadsPerClockCheck) {
      take_queued = false;
      queued_reads = 0;
    }
    double left = 0.0;
    if (!take_queued && !forever) {
      const auto now = Clock::now();
      if (!deadline)
        deadline = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
      left = std::chrono::duration<double>(*deadline - now).count();
      if (left <= 0) {
        left = 0.0;  // timeout 0 polls: take what is already queued
        if (++past_deadline > kFramesPastDeadline) return ReadStatus::kTimeout;
      }
    } else if (!take_queued) {
      left = -1.0;
    }
    double rx = 0.0;
    IoStatus st;
    if (fd_) {
      struct canfd_frame frame;
      st = io_->readFdFrame(frame, rx, left);
      if (st == IoStatus::kFrame) {
        std::lock_guard<std::mutex> lock(mutex_);
        decoder_->pushFd(frame, rx);
        last_rx_ = rx;
        take_queued = past_deadline == 0;  // once past the deadline, every frame counts against it
        continue;
      }
    } else {
      struct can_frame frame;
      st = io_->readFrame(frame, rx, left);
      if (st == IoStatus::kFrame) {
        std::lock_guard<std::mutex> lock(mutex_);
        decoder_->push(frame, rx);
        last_rx_ = rx;
        take_queued = past_deadline == 0;
        continue;
      }
    }
    if (st == IoStatus::kTimeout && take_queued) {
      take_queued = false;  // the queue is empty: now wait, against the deadline
      continue;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (st == IoStatus::kEndOfStream) {
      decoder_->flush();
      ended_ = true;
    } else if (!forever) {
      return ReadStatus::kTimeout;
    }
  }
}

ImuIntegrity CanImuSource::integrity() const {
  std::lock_guard<std::mutex> lock(mutex_);
  ImuIntegrity i = decoder_->integrity();
  i.bad_lines = io_->badInput();
  return i;
}

std::optional<ImuStatusReport> CanImuSource::lastStatus() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return decoder_->lastStatus();
}

}  // namespace nf::hal::can
