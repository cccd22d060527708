#pragma once
// Private to bench/src: several units' IMUs on CAN buses (docs/bench.md "Several units"). A unit's
// identifiers are its protocol's plus its id_offset on the bus, and its own IMU source sees the
// protocol's: OffsetFrameIo shifts them at the transport. On a simulated bus several units share,
// BusRouter hands each frame to the receiver whose filters pass it, as the controllers' receive
// filters do on a real shared bus.
#include <linux/can.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "nf/hal/can/frame_io.h"

namespace nf::hal::can {
struct ImuProfile;
}

namespace nf::bench::unit_detail {

/// Exact-match receive filters of a unit's data frames (one per identifier: EFF and RTR bits in
/// the match), its protocol's identifiers shifted by `id_offset`.
std::vector<struct can_filter> unitCanFilters(const hal::can::ImuProfile* profile, std::uint32_t id_offset);

/// Frames per sample a unit puts on its bus, its status frames averaged in.
double framesPerSample(const hal::can::ImuProfile* profile, double sample_rate_hz);

/// A transport whose identifiers are `offset` above what its user sees: written frames get it
/// added, read ones subtracted.
class OffsetFrameIo final : public hal::can::FrameIo {
 public:
  OffsetFrameIo(hal::can::FrameIo& inner, std::uint32_t offset) : inner_(inner), offset_(offset) {}
  OffsetFrameIo(std::unique_ptr<hal::can::FrameIo> inner, std::uint32_t offset)
      : owned_(std::move(inner)), inner_(*owned_), offset_(offset) {}
  hal::can::IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) override;
  hal::can::IoStatus readFdFrame(struct canfd_frame& frame, double& rx_time_s, double timeout_s) override;
  void writeFrame(const struct can_frame& frame) override { writeFrames(&frame, 1); }
  void writeFrames(const struct can_frame* frames, std::size_t count) override;
  void writeFdFrames(const struct canfd_frame* frames, std::size_t count) override;
  void interrupt() override { inner_.interrupt(); }
  std::string describe() const override { return inner_.describe(); }
  std::uint64_t badInput() const override { return inner_.badInput(); }

 private:
  std::unique_ptr<hal::can::FrameIo> owned_;
  hal::can::FrameIo& inner_;
  std::uint32_t offset_;
};

/// One simulated bus with several units on it: every frame a unit's emulator writes goes to the
/// receiver of the unit whose receive filters pass it (as the controllers' filters do on a shared
/// bus; a frame no filter passes is dropped), each receiver with its own transport. The bus's
/// bandwidth is the plan's to check (checkUnitBuses); this models who receives what. Writers on
/// any thread.
class BusRouter {
 public:
  /// `receivers[u]` takes the frames `filters[u]` passes; both outlive the router.
  BusRouter(std::vector<hal::can::FrameIo*> receivers, std::vector<std::vector<struct can_filter>> filters);
  /// A unit's emulator's end of the bus; lives as long as the router.
  hal::can::FrameIo& sender();
  void interrupt();

 private:
  class Sender;
  void route(const struct canfd_frame* frames, std::size_t count, bool fd);
  std::vector<hal::can::FrameIo*> receivers_;
  std::vector<std::vector<struct can_filter>> filters_;
  std::vector<std::unique_ptr<std::mutex>> locks_;  // one writer at a time per receiver
  std::unique_ptr<Sender> sender_;

 public:
  ~BusRouter();
  BusRouter(const BusRouter&) = delete;
  BusRouter& operator=(const BusRouter&) = delete;
};

}  // namespace nf::bench::unit_detail
