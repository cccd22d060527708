#pragma once
// IMU profiles (docs/imu-profiles.md): a JSON file that maps a vendor's DBC onto the bench's six
// channels, so that any IMU on the bus decodes through one path (ProfileDecoder) and the
// simulated IMU speaks it (ProfileEncoder). Everything the decoder needs per frame is resolved
// here once: the DBC signals, each channel's factor to SI, the axis map, the counter.
#include <linux/can.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "nf/hal/can/dbc.h"

namespace nf::hal::can {

/// A refused profile: what() is one line "PROFILE: JSON.PATH: what is wrong", or the DBC reader's
/// "DBC:LINE: ..." for a DBC that does not read.
class ProfileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ProfileQuantity { kRate, kIncrement };
enum class ProfileTimestamp { kCounter, kReceive };
/// Protocol-specific integrity fields the DBC cannot express: "nfbench" is the native protocol's
/// rolling counter (bits 52-55) and CRC-8 over id and bytes 0-6 (docs/can-imu-protocol.md §6).
enum class ProfileIntegrity { kNone, kNfbench };

/// Channel order everywhere: gyro x, y, z, accel x, y, z (the IMU case's axes).
inline constexpr std::size_t kProfileChannels = 6;
/// Messages one sample may span (the native protocol's six fill most of it).
inline constexpr std::size_t kMaxProfileMessages = 8;

struct ProfileChannel {
  std::size_t message = 0;  ///< index into ImuProfile::messages
  const dbc::Signal* signal = nullptr;
  ProfileQuantity quantity = ProfileQuantity::kRate;
  /// physical value × to_si = SI value (rad/s, rad, m/s², m/s), scale and sign included.
  double to_si = 1.0;
};

struct ProfileMessage {
  const dbc::Message* message = nullptr;
  /// The sample counter signal in this message, or nullptr.
  const dbc::Signal* counter = nullptr;
};

/// A built-in-test flag: set when (the signal's raw value & mask) != 0. A flag of its own is the
/// whole signal (mask all ones); flags packed into one signal select their bit or bits.
struct ProfileFlag {
  const dbc::Signal* signal = nullptr;
  std::uint64_t mask = ~std::uint64_t{0};
  std::uint16_t flag = 0;  ///< the BitFlag of docs/can-imu-protocol.md §5.1
};

struct ProfileStatus {
  const dbc::Message* message = nullptr;
  /// Whether the status signals ride in one of the sample's messages (sent with every sample)
  /// rather than in a message of their own (sent once per status period).
  int sample_message = -1;
  /// Each may be a multiplexed signal (mN) of a multiplexed status message: its value is then
  /// taken only from the frames whose multiplexor is N, and kept from the last such frame.
  const dbc::Signal* temperature = nullptr;
  const dbc::Signal* sample_counter = nullptr;
  std::vector<ProfileFlag> flags;
};

struct ImuProfile {
  std::string path;  ///< as given to loadImuProfile
  std::string name;
  std::string dbc_path;
  /// Shared so that copies of the profile keep every Signal pointer below valid.
  std::shared_ptr<const dbc::Database> dbc;
  std::array<ProfileChannel, kProfileChannels> channels{};
  /// body axis i = axis_sign[i] × case axis axis_index[i], for the gyro and the accelerometer alike.
  std::array<unsigned, 3> axis_index{0, 1, 2};
  std::array<double, 3> axis_sign{1.0, 1.0, 1.0};
  /// The sample's messages in the order the IMU sends them; the last closes the sample.
  std::vector<ProfileMessage> messages;
  unsigned counter_bits = 0;  ///< 0: no sample counter
  /// The width of status.sample_counter (at most 32; 0: none). Wider than counter_bits, it numbers
  /// the samples absolutely (docs/can-imu-protocol.md §7.1).
  unsigned status_counter_bits = 0;
  std::optional<ProfileStatus> status;
  double sample_rate_hz = 100.0;
  ProfileTimestamp timestamp = ProfileTimestamp::kCounter;
  ProfileIntegrity integrity = ProfileIntegrity::kNone;

  bool hasCounter() const { return counter_bits != 0; }
  /// Whether a message of the profile is longer than a classic frame's 8 bytes.
  bool needsCanFd() const;
  /// The index in `messages` of the frame's message, or -1.
  int messageIndex(std::uint32_t id, bool extended) const;
};

/// SocketCAN receive filters (CAN_RAW_FILTER) passing exactly the profile's data frames: one per
/// message of a sample and the status message, its id with the EFF and RTR bits in the match, so
/// that foreign traffic and remote frames of a busy bus never wake the reader. Error frames are
/// not subject to these (CAN_RAW_ERR_FILTER).
std::vector<struct can_filter> profileCanFilters(const ImuProfile& profile);

/// Reads and validates a profile and the DBC it names (relative to the profile's directory).
/// Throws ProfileError.
ImuProfile loadImuProfile(const std::string& path);

/// SI per unit of a unit name the profile allows for `quantity` of a gyro (`gyro`) or an
/// accelerometer channel; nullopt if the unit is not one of them.
std::optional<double> profileUnitToSi(const std::string& unit, bool gyro, ProfileQuantity quantity);

}  // namespace nf::hal::can
