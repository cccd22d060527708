#pragma once
// Private to bench/src: several units' IMUs on CAN buses (docs/bench.md "Several units"). A unit's
// identifiers are its protocol's plus its id_offset on the bus, and its own IMU source sees the
// protocol's: OffsetFrameIo shifts them at the transport. Several units on one simulated bus share
// one socketpair, written under one lock and read through BusDemux, which hands each unit the
// frames its receive filters pass, as the kernel's filters do on a real SocketCAN bus.
#include <linux/can.h>

#include <condition_variable>
#include <cstdint>
#include <deque>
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

/// Serialises several writers of one transport (the units' emulators on a shared bus).
class LockedWriter final : public hal::can::FrameIo {
 public:
  explicit LockedWriter(hal::can::FrameIo& inner) : inner_(inner) {}
  hal::can::IoStatus readFrame(struct can_frame&, double&, double) override { return hal::can::IoStatus::kEndOfStream; }
  void writeFrame(const struct can_frame& frame) override { writeFrames(&frame, 1); }
  void writeFrames(const struct can_frame* frames, std::size_t count) override;
  void writeFdFrames(const struct canfd_frame* frames, std::size_t count) override;
  void interrupt() override { inner_.interrupt(); }
  std::string describe() const override { return inner_.describe(); }

 private:
  hal::can::FrameIo& inner_;
  std::mutex mutex_;
};

/// One bus read by several units: whichever unit needs a frame reads the transport and files
/// every frame under the unit whose filters pass it (others are dropped, as a filter drops them).
/// Any number of threads, one per unit.
class BusDemux {
 public:
  BusDemux(hal::can::FrameIo& rx, std::vector<std::vector<struct can_filter>> filters);
  ~BusDemux();
  BusDemux(const BusDemux&) = delete;
  BusDemux& operator=(const BusDemux&) = delete;
  hal::can::IoStatus read(std::size_t unit, struct canfd_frame& frame, double& rx_time_s, double timeout_s);
  void interrupt();

  /// Unit `unit`'s view of the bus (what its filters pass); lives as long as the demux.
  hal::can::FrameIo& view(std::size_t unit);

 private:
  struct Item {
    struct canfd_frame frame;
    double t;
  };
  class View;
  hal::can::FrameIo& rx_;
  std::vector<std::vector<struct can_filter>> filters_;
  std::vector<std::deque<Item>> queues_;
  std::vector<std::unique_ptr<View>> views_;
  std::mutex mutex_;
  std::vector<std::condition_variable> cvs_;  // one per unit: a frame filed for it, or the reading to take
  std::vector<bool> waiting_;
  bool reading_ = false;
  void handOver();
  bool ended_ = false;
};

}  // namespace nf::bench::unit_detail
