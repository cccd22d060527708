#pragma once
// nf::hal::ImuSource over any FrameIo (SocketCAN, socketpair, SLCAN, candump replay): reads
// frames, reassembles samples with SampleAssembler, keeps the integrity counters and the last
// status frame.
#include <memory>
#include <mutex>
#include <string>

#include "nf/hal/can/codec.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/imu_source.h"

namespace nf::hal::can {

class CanImuSource : public ImuSource {
 public:
  /// `io` must outlive the source. sample_rate is the IMU's configured output rate [Hz] (the
  /// protocol carries counters, not times: t = (seq+1)/rate).
  CanImuSource(FrameIo& io, double sample_rate, unsigned reorder_depth = 3);
  /// Owning variant.
  CanImuSource(std::unique_ptr<FrameIo> io, double sample_rate, unsigned reorder_depth = 3);
  /// Frames decoded by `decoder` (a ProfileDecoder for a vendor protocol) instead of the native
  /// protocol's SampleAssembler. `io` must outlive the source.
  CanImuSource(FrameIo& io, std::unique_ptr<FrameDecoder> decoder, double sample_rate);
  CanImuSource(std::unique_ptr<FrameIo> io, std::unique_ptr<FrameDecoder> decoder, double sample_rate);

  /// kSample, kTimeout when no complete sample arrived within timeout_s (< 0: wait forever), or
  /// kEndOfStream once the transport ended and every complete sample was delivered.
  ReadStatus read(est::ImuSample& sample, double timeout_s) override;
  ImuIntegrity integrity() const override;
  std::optional<ImuStatusReport> lastStatus() const override;
  double sampleRate() const override { return rate_; }
  std::string identity() const override { return "CAN IMU on " + io_->describe(); }

  FrameIo& io() { return *io_; }

 private:
  std::unique_ptr<FrameIo> owned_;
  FrameIo* io_;
  double rate_;
  mutable std::mutex mutex_;  // guards decoder_ for integrity()/lastStatus() from other threads
  std::unique_ptr<FrameDecoder> decoder_;
  bool fd_ = false;  // the decoder's protocol has CAN FD frames
  bool ended_ = false;
  double last_rx_ = 0.0;  // receive time of the newest frame pushed (CLOCK_REALTIME)
};

}  // namespace nf::hal::can
