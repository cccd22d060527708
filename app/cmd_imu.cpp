// nfbench imu: read a CAN IMU from the shell, in its native protocol or through an IMU profile
// (docs/imu-profiles.md): `monitor` prints decoded samples and the integrity counters, `record`
// writes the samples to an IMU file (docs/imu-file-format.md) for `align` and `allan`.
#include <linux/can/raw.h>
#include <sys/socket.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/imu_file.h"
#include "nf/estimation/units.h"
#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"
#include "nf/hal/can/slcan.h"

namespace nf::app {
namespace {

struct ImuArgs {
  std::string connect;
  std::string profile;
  double rate_hz = 0.0;  // 0: the profile's, else 100
  int bitrate = 1000000;
  double timeout_s = 2.0;
  std::uint64_t count = 0;  // 0: until the stream ends
  std::uint64_t every = 0;  // 0: once per second of samples
  std::string out;
};

struct OpenImu {
  std::shared_ptr<const hal::can::ImuProfile> profile;
  std::unique_ptr<hal::can::FrameIo> io;
  std::unique_ptr<hal::can::CanImuSource> source;
};

OpenImu open(const ImuArgs& args) {
  OpenImu imu;
  if (!args.profile.empty()) {
    try {
      imu.profile = std::make_shared<const hal::can::ImuProfile>(hal::can::loadImuProfile(args.profile));
    } catch (const hal::can::ProfileError& e) {
      throw std::runtime_error(std::string("--profile: ") + e.what());
    }
  }
  double rate = args.rate_hz;
  if (rate == 0.0) rate = imu.profile ? imu.profile->sample_rate_hz : 100.0;
  requireRange("--rate", rate, 1.0, 10000.0);
  const std::string& url = args.connect;
  const auto colon = url.find(':');
  const std::string scheme = colon == std::string::npos ? "" : url.substr(0, colon);
  const std::string where = colon == std::string::npos ? "" : url.substr(colon + 1);
  if (where.empty() || (scheme != "socketcan" && scheme != "slcan" && scheme != "candump")) {
    throw std::runtime_error("--connect '" + url +
                             "': must be socketcan:INTERFACE, slcan:tcp://HOST:PORT, slcan:DEVICE or candump:FILE");
  }
  const bool fd = imu.profile && imu.profile->needsCanFd();
  if (scheme == "socketcan") {
    auto socket = hal::can::openSocketCan(where);
    if (imu.profile) {
      // The native acceptance filter passes only 0x100..0x107; a profile's ids are its own.
      const struct can_filter all { 0, 0 };
      if (::setsockopt(socket->fd(), SOL_CAN_RAW, CAN_RAW_FILTER, &all, sizeof all) != 0) {
        throw std::runtime_error("--connect '" + url + "': setsockopt(CAN_RAW_FILTER): " + std::strerror(errno));
      }
      if (fd) socket->enableCanFd();
    }
    imu.io = std::move(socket);
  } else if (fd) {
    throw std::runtime_error("--connect '" + url + "': the profile needs CAN FD, which only socketcan carries");
  } else if (scheme == "slcan") {
    hal::can::SlcanOptions o;
    o.bitrate = args.bitrate;
    imu.io = hal::can::openSlcan(where, o);
  } else {
    imu.io = std::make_unique<hal::can::CandumpReplayIo>(where);
  }
  if (imu.profile) {
    imu.source = std::make_unique<hal::can::CanImuSource>(
        *imu.io, std::make_unique<hal::can::ProfileDecoder>(*imu.profile), rate);
  } else {
    imu.source = std::make_unique<hal::can::CanImuSource>(*imu.io, rate);
  }
  return imu;
}

constexpr const char* kMonitorHeader =
    "seq,t_s,gyro_x_deg_s,gyro_y_deg_s,gyro_z_deg_s,accel_x_m_s2,accel_y_m_s2,accel_z_m_s2,frames,samples,dropped,"
    "incomplete,duplicated,out_of_order,crc_errors,bad_dlc,rolling_counter_errors,unknown_frames,temperature_c,"
    "bit_flags";

void printRow(const est::ImuSample& s, const hal::ImuSource& source) {
  const hal::ImuIntegrity i = source.integrity();
  const auto status = source.lastStatus();
  std::ostringstream row;
  row << std::setprecision(10) << s.seq << "," << s.t;
  for (int k = 0; k < 3; ++k) row << "," << s.dtheta[k] / s.dt * units::kDegPerRad;
  for (int k = 0; k < 3; ++k) row << "," << s.dv[k] / s.dt;
  row << "," << i.frames << "," << i.samples << "," << i.dropped_samples << "," << i.incomplete_samples << ","
      << i.duplicated_samples << "," << i.out_of_order_samples << "," << i.crc_errors << "," << i.bad_dlc << ","
      << i.rolling_counter_errors << "," << i.unknown_frames << ",";
  if (status) row << status->temperature_c;
  row << ",";
  if (status) row << status->bit_flags;
  std::cout << row.str() << "\n" << std::flush;
}

void monitor(const ImuArgs& args) {
  OpenImu imu = open(args);
  const std::uint64_t every =
      args.every > 0 ? args.every : static_cast<std::uint64_t>(std::max(1.0, std::round(imu.source->sampleRate())));
  std::cout << kMonitorHeader << "\n";
  est::ImuSample s, last;
  std::uint64_t n = 0;
  bool printed_last = true;
  while (args.count == 0 || n < args.count) {
    const hal::ReadStatus st = imu.source->read(s, args.timeout_s);
    if (st == hal::ReadStatus::kEndOfStream) break;
    if (st == hal::ReadStatus::kTimeout) {
      throw std::runtime_error("no sample for " + numberText(args.timeout_s) + " s (--timeout) on " +
                               imu.source->identity());
    }
    ++n;
    last = s;
    printed_last = n % every == 0;
    if (printed_last) printRow(s, *imu.source);
  }
  if (n > 0 && !printed_last) printRow(last, *imu.source);  // the counters at the end
}

void record(const ImuArgs& args) {
  OpenImu imu = open(args);
  bench::ImuFileMetadata meta;
  meta.rate_hz = imu.source->sampleRate();
  meta.profile = est::TableProfile::kStatic;
  std::ofstream file(args.out, std::ios::binary);
  if (!file) throw std::runtime_error("FILE " + args.out + ": cannot open for writing");
  std::uint64_t n = 0;
  try {
    bench::ImuFileWriter writer(file, meta, args.out);
    est::ImuSample s;
    while (args.count == 0 || n < args.count) {
      const hal::ReadStatus st = imu.source->read(s, args.timeout_s);
      if (st == hal::ReadStatus::kEndOfStream) break;
      if (st == hal::ReadStatus::kTimeout) {
        throw std::runtime_error("no sample for " + numberText(args.timeout_s) + " s (--timeout) on " +
                                 imu.source->identity());
      }
      writer.write(s);
      ++n;
    }
    file.flush();
    if (!file) throw std::runtime_error(args.out + ": write failed");
  } catch (...) {
    file.close();
    std::remove(args.out.c_str());
    throw;
  }
  const hal::ImuIntegrity i = imu.source->integrity();
  std::cerr << "nfbench imu: recorded " << n << " samples to " << args.out << " (dropped " << i.dropped_samples
            << ", incomplete " << i.incomplete_samples << ", crc errors " << i.crc_errors << ")\n";
}

}  // namespace

void addImuCommand(CLI::App& app) {
  auto args = std::make_shared<ImuArgs>();
  CLI::App* cmd = app.add_subcommand("imu", "Read a CAN IMU (native protocol or an IMU profile): monitor, record");
  cmd->require_subcommand(1);
  cmd->fallthrough();
  cmd->add_option("--connect", args->connect,
                  "socketcan:INTERFACE, slcan:tcp://HOST:PORT, slcan:DEVICE or candump:FILE")
      ->required();
  cmd->add_option("--profile", args->profile, "IMU profile JSON (docs/imu-profiles.md); default: the native protocol");
  cmd->add_option("--rate", args->rate_hz, "sample rate [Hz] (default: the profile's, or 100)");
  cmd->add_option("--bitrate", args->bitrate, "SLCAN bit rate")->capture_default_str();
  cmd->add_option("--timeout", args->timeout_s, "seconds without a sample that end the command with an error")
      ->capture_default_str();
  cmd->add_option("--count", args->count, "stop after this many samples (0: at the end of the stream)")
      ->capture_default_str();

  CLI::App* mon = cmd->add_subcommand("monitor", "print decoded samples and the integrity counters (CSV)");
  mon->add_option("--every", args->every, "print every Nth sample (default: once per second of samples)");
  mon->callback([args] {
    requireRange("--timeout", args->timeout_s, 0.001, 3600.0);
    monitor(*args);
  });
  CLI::App* rec = cmd->add_subcommand("record", "write the samples to an IMU file (nfbench-imu-1)");
  rec->add_option("FILE", args->out, "output file")->required();
  rec->callback([args] {
    requireRange("--timeout", args->timeout_s, 0.001, 3600.0);
    record(*args);
  });
}

}  // namespace nf::app
