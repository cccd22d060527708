#include "nf/hal/can/sim_imu.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "nf/hal/hal_error.h"

namespace nf::hal::can {

namespace {
struct Held {
  std::array<struct can_frame, kFramesPerSample> frames;
  std::uint64_t drop_mask;
};
}  // namespace

SimImu::SimImu(FrameIo& out, SampleFn next, SimImuConfig config)
    : out_(out), next_(std::move(next)), config_(std::move(config)) {
  if (!(config_.sample_rate > 0.0)) throw HalError(HalErrorKind::kConfig, "SimImu sample_rate must be > 0 Hz");
  if (config_.profile) {
    profile_encoder_ = std::make_unique<ProfileEncoder>(*config_.profile);
    for (const Fault& f : config_.faults) {
      const bool applies = f.kind == FaultKind::kDropFrame || f.kind == FaultKind::kDuplicate ||
                           f.kind == FaultKind::kStallVirtual || f.kind == FaultKind::kStallWall;
      if (!applies) {
        throw HalError(HalErrorKind::kConfig,
                       "SimImu fault at sample " + std::to_string(f.seq) + ": not available with an IMU profile");
      }
      if (f.frame >= config_.profile->messages.size()) {
        throw HalError(HalErrorKind::kConfig, "SimImu fault at sample " + std::to_string(f.seq) + ": frame " +
                                                  std::to_string(f.frame) + " is not a message of the profile");
      }
    }
  }
  for (const Fault& f : config_.faults) {
    if (!config_.profile && f.frame >= kFramesPerSample) {
      throw HalError(HalErrorKind::kConfig, "SimImu fault at sample " + std::to_string(f.seq) + ": frame " +
                                                std::to_string(f.frame) + " is not 0-5");
    }
  }
}

SimImu::~SimImu() {
  stop();
}

void SimImu::start() {
  thread_ = std::thread([this] { loop(); });
}

void SimImu::stop() {
  stop_ = true;
  if (thread_.joinable()) {
    out_.interrupt();
    thread_.join();
  }
}

void SimImu::join() {
  if (thread_.joinable()) thread_.join();
}

void SimImu::run() {
  loop();
}

std::string SimImu::error() const {
  std::lock_guard<std::mutex> lock(error_mutex_);
  return error_;
}

void SimImu::send(const struct can_frame& f) {
  pending_.push_back(f);
  if (pending_.size() >= batchFrames()) flush();
}

std::size_t SimImu::batchFrames() const {
  return kFramesPerSample * std::max<std::size_t>(1, config_.samples_per_write);
}

void SimImu::flush() {
  if (pending_.empty()) return;
  out_.writeFrames(pending_.data(), pending_.size());
  frames_sent_ += pending_.size();
  pending_.clear();
}

void SimImu::sendSample(const std::array<struct can_frame, kFramesPerSample>& frames, std::uint64_t drop_mask) {
  // One batch per sample (or per samples_per_write samples): one system call and one wake-up of
  // the reader instead of six.
  for (unsigned i = 0; i < kFramesPerSample; ++i) {
    if (!(drop_mask & (1u << i))) pending_.push_back(frames[i]);
  }
  if (pending_.size() >= batchFrames()) flush();
}

void SimImu::stallWall(double seconds) {
  // In short sleeps: stop() must end a stall at once (an operator's Ctrl-C tears the devices down
  // while the IMU is silent), not after it.
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(seconds));
  while (!stop_ && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void SimImu::loopProfile() {
  const auto status_every =
      static_cast<std::uint64_t>(std::max(1.0, std::round(config_.status_period_s * config_.sample_rate)));
  const std::size_t per_sample = config_.profile->messages.size();
  const std::size_t batch = per_sample * std::max<std::size_t>(1, config_.samples_per_write);
  std::array<struct canfd_frame, kMaxProfileMessages> encoded;
  // A CAN FD profile goes out as FD frames (the transport must be in FD mode); a classic one as
  // classic frames, so that it runs on every transport.
  const bool fd = config_.profile->needsCanFd();
  std::vector<struct canfd_frame> pending_fd;
  auto flush_all = [&] {
    flush();
    if (pending_fd.empty()) return;
    out_.writeFdFrames(pending_fd.data(), pending_fd.size());
    frames_sent_ += pending_fd.size();
    pending_fd.clear();
  };
  auto queue = [&](const struct canfd_frame& f) {
    if (fd) {
      pending_fd.push_back(f);
    } else {
      pending_.push_back(ProfileEncoder::toClassic(f));
    }
  };
  ImuStatusReport status;
  status.temperature_c = config_.temperature_c;
  status.bit_flags = config_.bit_flags;
  std::uint64_t stall_until = 0;
  bool stalling = false;
  try {
    while (!stop_ && (config_.max_samples == 0 || produced_ < config_.max_samples)) {
      if (config_.source_would_wait && (!pending_.empty() || !pending_fd.empty()) && config_.source_would_wait()) {
        flush_all();
      }
      const est::ImuSample s = counted(next_());
      ++produced_;
      std::uint64_t drop = 0;
      bool duplicate = false;
      for (const Fault& f : config_.faults) {
        if (f.seq != s.seq) continue;
        if (f.kind == FaultKind::kDropFrame) drop |= 1u << f.frame;
        if (f.kind == FaultKind::kDuplicate) duplicate = true;
        if (f.kind == FaultKind::kStallVirtual) {
          stalling = true;
          stall_until = s.seq + static_cast<std::uint64_t>(std::llround(f.duration_s * config_.sample_rate));
        }
        if (f.kind == FaultKind::kStallWall) {
          flush_all();
          stallWall(f.duration_s);
        }
      }
      if (stalling && s.seq < stall_until) continue;
      stalling = false;
      profile_encoder_->encode(s, status, encoded.data());
      for (int copy = 0; copy < (duplicate ? 2 : 1); ++copy) {
        for (std::size_t k = 0; k < per_sample; ++k) {
          if (!(drop & (1u << k))) queue(encoded[k]);
        }
      }
      if ((s.seq + 1) % status_every == 0) {
        status.sample_counter = static_cast<std::uint32_t>(s.seq);
        if (auto f = profile_encoder_->encodeStatus(status)) queue(*f);
      }
      if (config_.samples_per_write <= 1 || pending_.size() + pending_fd.size() >= batch) flush_all();
    }
    flush_all();
  } catch (const HalError& e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!stop_) error_ = e.what();
    return;
  }
  if (!stop_ && config_.end_stream_when_done) out_.interrupt();
}

void SimImu::loop() {
  if (profile_encoder_) {
    loopProfile();
    return;
  }
  const auto status_every =
      static_cast<std::uint64_t>(std::max(1.0, std::round(config_.status_period_s * config_.sample_rate)));
  std::uint16_t flags = config_.bit_flags;
  std::uint64_t stall_until = 0;  // samples with seq < this are not sent
  bool stalling = false;
  std::vector<Held> reorder_held;
  std::vector<Held> burst_held;
  std::uint64_t burst_left = 0;
  try {
    while (!stop_ && (config_.max_samples == 0 || produced_ < config_.max_samples)) {
      if (config_.source_would_wait && !pending_.empty() && config_.source_would_wait()) flush();
      const est::ImuSample s = counted(next_());
      ++produced_;
      std::uint64_t drop = 0;
      bool duplicate = false, reorder = false;
      for (const Fault& f : config_.faults) {
        if (f.seq != s.seq) continue;
        switch (f.kind) {
          case FaultKind::kDropFrame:
            drop |= 1u << f.frame;
            break;
          case FaultKind::kStallVirtual:
            stalling = true;
            stall_until = s.seq + static_cast<std::uint64_t>(std::llround(f.duration_s * config_.sample_rate));
            break;
          case FaultKind::kStallWall:
            flush();  // what was sent before the stall arrives before it
            stallWall(f.duration_s);
            break;
          case FaultKind::kReorder:
            reorder = true;
            break;
          case FaultKind::kDuplicate:
            duplicate = true;
            break;
          case FaultKind::kBurst:
            burst_left = std::max<std::uint64_t>(burst_left, f.count);
            break;
          case FaultKind::kCorruptCrc:
          case FaultKind::kBadDlc:
            break;  // applied to the encoded frame below
        }
      }
      if (stalling && s.seq < stall_until) continue;  // the IMU is silent: nothing encoded, counters unused
      stalling = false;

      auto frames = encoder_.encode(s, &flags);
      for (const Fault& f : config_.faults) {
        if (f.seq != s.seq) continue;
        if (f.kind == FaultKind::kCorruptCrc) frames[f.frame].data[kCrcByte] ^= 0x5A;
        if (f.kind == FaultKind::kBadDlc) frames[f.frame].len = kPayloadBytes - 1;
      }

      if (burst_left > 0) {
        burst_held.push_back({frames, drop});
        if (--burst_left == 0) {
          for (const Held& h : burst_held) sendSample(h.frames, h.drop_mask);
          burst_held.clear();
        }
      } else if (reorder) {
        reorder_held.push_back({frames, drop});
      } else {
        sendSample(frames, drop);
        if (duplicate) sendSample(frames, drop);
        for (const Held& h : reorder_held) sendSample(h.frames, h.drop_mask);
        reorder_held.clear();
      }
      if (config_.samples_per_write <= 1) flush();
      if ((s.seq + 1) % status_every == 0) {
        ImuStatusReport st;
        st.temperature_c = config_.temperature_c;
        st.bit_flags = flags;
        st.sample_counter = static_cast<std::uint32_t>(s.seq);
        send(encoder_.encodeStatus(st));
      }
    }
    for (const Held& h : burst_held) sendSample(h.frames, h.drop_mask);
    for (const Held& h : reorder_held) sendSample(h.frames, h.drop_mask);
    flush();
  } catch (const HalError& e) {
    // The consumer went away or stop() interrupted the write: the thread's normal end.
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!stop_) error_ = e.what();
    return;
  }
  if (!stop_ && config_.end_stream_when_done) out_.interrupt();
}

}  // namespace nf::hal::can
