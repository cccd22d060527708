#include "nf/hal/can/can_imu_source.h"

#include <chrono>
#include <cmath>

#include "nf/hal/hal_error.h"

namespace nf::hal::can {

namespace {
double checkedRate(double rate) {
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    throw HalError(HalErrorKind::kConfig, "CAN IMU sample_rate must be > 0 Hz, got " + std::to_string(rate));
  }
  return rate;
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
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(forever ? 0.0 : timeout_s));
  // Frames keep coming past the deadline only while they are already queued; a bus carrying
  // frames but no complete sample (all foreign or corrupt) still times out after this many.
  constexpr int kFramesPastDeadline = 64;
  int past_deadline = 0;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (auto s = decoder_->pop()) {
        sample = *s;
        return ReadStatus::kSample;
      }
    }
    if (ended_) return ReadStatus::kEndOfStream;
    double left = -1.0;
    if (!forever) {
      left = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (left <= 0) {
        left = 0.0;  // timeout 0 polls: take what is already queued
        if (++past_deadline > kFramesPastDeadline) return ReadStatus::kTimeout;
      }
    }
    double rx = 0.0;
    IoStatus st;
    if (fd_) {
      struct canfd_frame frame;
      st = io_->readFdFrame(frame, rx, left);
      if (st == IoStatus::kFrame) {
        std::lock_guard<std::mutex> lock(mutex_);
        decoder_->pushFd(frame, rx);
        continue;
      }
    } else {
      struct can_frame frame;
      st = io_->readFrame(frame, rx, left);
      if (st == IoStatus::kFrame) {
        std::lock_guard<std::mutex> lock(mutex_);
        decoder_->push(frame, rx);
        continue;
      }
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
