#pragma once
// The simulated CAN IMU: turns the simulated world's samples into the protocol's frames on any
// FrameIo (socketpair, SLCAN adapter role, candump log, SocketCAN), with fault injection. A thread
// loops next sample -> encode -> blocking write, so at speed "max" the world advances exactly as
// fast as the consumer reads (the transport's queue is the only lead).
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "nf/estimation/imu_sample.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::hal::can {

enum class FaultKind {
  kDropFrame,     ///< frame `frame` of sample `seq` is lost on the bus (its rolling counter is used up)
  kCorruptCrc,    ///< frame `frame` of sample `seq` goes out with a wrong CRC
  kBadDlc,        ///< frame `frame` of sample `seq` goes out with DLC 7
  kReorder,       ///< sample `seq` is sent after sample seq+1
  kDuplicate,     ///< sample `seq` is sent twice
  kStallVirtual,  ///< the IMU sends nothing for `duration_s` of IMU time from sample `seq` on
  kStallWall,     ///< the IMU pauses `duration_s` of wall time before sample `seq` (data intact)
  kBurst,         ///< samples seq .. seq+count-1 are held and sent back to back (data intact)
};

struct Fault {
  FaultKind kind = FaultKind::kDropFrame;
  std::uint64_t seq = 0;
  unsigned frame = 0;       ///< 0..5 for the per-frame faults
  double duration_s = 0.0;  ///< stalls
  unsigned count = 0;       ///< burst length
};

struct SimImuConfig {
  double sample_rate = 100.0;  ///< must match the world's [Hz]
  double status_period_s = kStatusPeriodS;
  double temperature_c = 25.0;
  std::uint16_t bit_flags = 0;
  std::uint64_t max_samples = 0;     ///< stop after this many samples (0: until stop())
  bool end_stream_when_done = true;  ///< interrupt() the transport after max_samples: readers see EOF
  std::vector<Fault> faults;
  /// Samples written per system call. 1 (the default) sends each sample as it is made; more
  /// trades latency for throughput when the consumer reads as fast as it can (speed "max").
  std::size_t samples_per_write = 1;
  /// When set and true before a sample is asked for, the source is about to wait for the consumer
  /// (the world's lockstep): the batch so far is written first, or both sides would wait forever.
  std::function<bool()> source_would_wait;
  /// Speak this profile's protocol (docs/imu-profiles.md) instead of the native one. Its frames
  /// must fit the transport's classic CAN frames. Of the faults, kDropFrame (`frame` indexes the
  /// profile's messages), kDuplicate, kStallVirtual and kStallWall apply.
  std::shared_ptr<const ImuProfile> profile;
  /// The IMU's sample counter at its first sample, added to the world's: an IMU that has been
  /// running a while, for a receiver joining mid-stream (docs/can-imu-protocol.md §7). Faults'
  /// `seq` count in this numbering. A test and tool option: the world's lockstep counts from 0.
  std::uint64_t first_counter = 0;
};

class SimImu {
 public:
  using SampleFn = std::function<est::ImuSample()>;

  /// `out` must outlive the SimImu. `next` is called once per IMU period (on the SimImu thread).
  SimImu(FrameIo& out, SampleFn next, SimImuConfig config);
  ~SimImu();  ///< stop()s
  SimImu(const SimImu&) = delete;
  SimImu& operator=(const SimImu&) = delete;

  /// The simulated world as the sample source (the world must outlive the SimImu).
  static SampleFn fromWorld(sim::SimWorld& world) {
    return [&world] { return world.nextSample(); };
  }

  void start();  ///< run on a thread
  /// Set the stop flag, interrupt the transport (wakes a blocked write), join. Idempotent.
  void stop();
  /// Run on the calling thread until max_samples or stop() (for writing logs deterministically).
  void run();
  /// Wait for the thread to end on its own (max_samples reached or the consumer went away).
  void join();

  std::uint64_t samplesProduced() const { return produced_; }
  std::uint64_t framesSent() const { return frames_sent_; }
  /// Why the thread ended, when a transport error ended it ("" otherwise).
  std::string error() const;

 private:
  void loop();
  void loopProfile();
  est::ImuSample counted(est::ImuSample s) const {
    s.seq += config_.first_counter;
    return s;
  }
  void send(const struct can_frame& f);
  void flush();
  void stallWall(double seconds);
  std::size_t batchFrames() const;
  void sendSample(const std::array<struct can_frame, kFramesPerSample>& frames, std::uint64_t drop_mask);

  FrameIo& out_;
  SampleFn next_;
  SimImuConfig config_;
  SampleEncoder encoder_;
  std::unique_ptr<ProfileEncoder> profile_encoder_;
  std::vector<struct can_frame> pending_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> produced_{0};
  std::atomic<std::uint64_t> frames_sent_{0};
  mutable std::mutex error_mutex_;
  std::string error_;
};

}  // namespace nf::hal::can
