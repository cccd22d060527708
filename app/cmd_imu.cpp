// nfbench imu: read a CAN IMU from the shell, in its native protocol or through an IMU profile
// (docs/imu-profiles.md): `monitor` prints decoded samples and the integrity counters, `record`
// writes the samples to an IMU file (docs/imu-file-format.md) for `align` and `allan`.
#include <signal.h>  // NOLINT(modernize-deprecated-headers): sigaction is POSIX <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/build_info.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/imu_clock.h"
#include "nf/bench/imu_file.h"
#include "nf/core/units.h"
#include "nf/hal/device_url.h"
#include "nf/input/output_file.h"

namespace nf::app {
namespace {

// A recording stopped by SIGINT, SIGTERM or SIGHUP: 128 + SIGINT, what a shell shows for Ctrl-C.
constexpr int kExitInterrupted = 130;

struct ImuArgs {
  std::string connect;
  std::string profile;
  double rate_hz = 0.0;  // 0: the profile's, else 100
  int bitrate = hal::kDefaultSlcanBitrate;
  double timeout_s = 2.0;
  std::uint64_t count = 0;  // 0: until the stream ends
  std::uint64_t every = 0;  // 0: once per second of samples
  std::string out;
};

// The --connect URL as the plan's IMU config; the factory opens it (device_factory.h).
// `dbc_path`, when given, receives the DBC file the profile reads (an input FILE must not replace).
std::unique_ptr<bench::ImuLink> open(const ImuArgs& args, std::string* dbc_path = nullptr) {
  bench::ImuConfig config;
  config.profile = args.profile;
  config.sample_rate_hz = args.rate_hz;  // 0: the profile's, else 100
  config.bitrate = args.bitrate;
  const std::string& url = args.connect;
  bench::ImuNames names;
  names.profile = "--profile";
  names.rate = "--rate";
  names.source = "--connect '" + url + "'";
  const std::shared_ptr<const hal::can::ImuProfile> profile = bench::loadImuProfile(config, "", names);
  if (dbc_path && profile) *dbc_path = bench::describeImuProfile(*profile).dbc_path;
  if (config.sample_rate_hz == 0.0)
    config.sample_rate_hz = profile ? bench::describeImuProfile(*profile).sample_rate_hz : 100.0;
  requireRange("--rate", config.sample_rate_hz, 1.0, 10000.0);
  const auto colon = url.find(':');
  const std::string scheme = colon == std::string::npos ? "" : url.substr(0, colon);
  const std::string where = colon == std::string::npos ? "" : url.substr(colon + 1);
  if (where.empty() || (scheme != "socketcan" && scheme != "slcan" && scheme != "candump")) {
    throw std::runtime_error("--connect '" + url +
                             "': must be socketcan:INTERFACE, slcan:tcp://HOST:PORT, slcan:DEVICE or candump:FILE");
  }
  if (scheme == "socketcan") {
    config.kind = bench::ImuKind::kSocketCan;
    config.interface = where;
  } else if (scheme == "slcan") {
    config.kind = bench::ImuKind::kSlcan;
    config.port = where;
  } else {
    config.kind = bench::ImuKind::kCandump;
    config.file = where;
  }
  std::unique_ptr<bench::ImuLink> link;
  inOperatorWords(bench::DeviceRole::kImu, "connect", [&] { link = bench::openImu(config, "", names, profile); });
  return link;
}

// What the link delivered that did not make a sample, or "" when nothing came at all.
std::string unusable(const hal::ImuIntegrity& i) {
  if (i.frames == 0 && i.unknown_frames == 0 && i.bad_lines > 0)
    return "all " + std::to_string(i.bad_lines) + " lines unparsable";
  if (i.frames == 0 && i.unknown_frames > 0)
    return std::to_string(i.unknown_frames) + " frames, none with the IMU's identifiers" +
           (i.bad_lines > 0 ? ", " + std::to_string(i.bad_lines) + " lines unparsable" : "");
  if (i.frames > 0)
    return std::to_string(i.frames) + " of the IMU's frames, none made a sample (crc errors " +
           std::to_string(i.crc_errors) + ", bad dlc " + std::to_string(i.bad_dlc) + ", incomplete " +
           std::to_string(i.incomplete_samples) + ", lines unparsable " + std::to_string(i.bad_lines) + ")";
  return "";
}

// No sample within --timeout: the IMU's timeout in operator words, the count of seconds after it.
[[noreturn]] void throwSilent(const ImuArgs& args, const hal::ImuSource& imu) {
  const std::string what = unusable(imu.integrity());
  const std::string detail = "no sample for " + numberText(args.timeout_s) + " s (--timeout) on " + imu.identity() +
                             (what.empty() ? "" : ": " + what);
  throw OperatorError(
      bench::explainDeviceError(hal::HalErrorKind::kTimeout, detail, {bench::DeviceRole::kImu, "read"}).oneLine());
}

// A stream that ended without one sample is a failure (most often the wrong --profile): the
// frames it did carry are named, so the operator sees whose they were.
void requireSamples(std::uint64_t samples, const ImuArgs& args, const hal::ImuSource& imu) {
  const hal::ImuIntegrity i = imu.integrity();
  const std::string unknown = bench::unknownFramesSummary(i);
  if (samples > 0) {
    if (!unknown.empty()) std::cerr << "nfbench imu: " << unknown << "\n";
    return;
  }
  std::string what = "--connect '" + args.connect + "': no sample decoded";
  what += args.profile.empty() ? " (native protocol)" : " through --profile " + args.profile;
  what += " from " + std::to_string(i.frames + i.unknown_frames + i.error_frames) +
          " frames: " + std::to_string(i.frames) + " of the IMU's messages (incomplete " +
          std::to_string(i.incomplete_samples) + ", bad DLC " + std::to_string(i.bad_dlc) + ", CRC errors " +
          std::to_string(i.crc_errors) + ")";
  if (!unknown.empty()) what += ", " + unknown;
  throw std::runtime_error(what);
}

// A live link (SLCAN, SocketCAN) that ends before its first sample did not work: a device that
// answered with nothing usable must not end "successfully" with no data. A replayed log may be
// empty; that is the log's business.
void requireSomeSample(const ImuArgs& args, const hal::ImuSource& imu, std::uint64_t samples,
                       std::chrono::steady_clock::time_point opened) {
  if (samples > 0 || args.connect.rfind("candump:", 0) == 0) return;
  const double after_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - opened).count();
  const std::string what = unusable(imu.integrity());
  throw OperatorError("--connect '" + args.connect + "': the link ended after " +
                      numberText(std::round(after_s * 10) / 10) + " s with no frame decoded (" +
                      (what.empty() ? "nothing received" : what) + ")");
}

constexpr const char* kMonitorHeader =
    "seq,t_s,gyro_x_deg_s,gyro_y_deg_s,gyro_z_deg_s,accel_x_m_s2,accel_y_m_s2,accel_z_m_s2,frames,samples,dropped,"
    "incomplete,duplicated,out_of_order,crc_errors,bad_dlc,rolling_counter_errors,unknown_frames,temperature_c,"
    "bit_flags,error_frames,bad_lines,resyncs,provisional_samples,seq_provisional,bad_values,mixed_samples,"
    "counter_wrap_suspects,imu_clock_ppm,imu_clock_resyncs";

// The IMU's clock against the host's (bench::ImuClockEstimator, docs/bench.md "Timing without a
// latch"): empty until two samples with host times have come (a replayed log older than a minute
// has none).
void printRow(const est::ImuSample& s, const hal::ImuSource& source, const bench::ImuClockEstimator& clock) {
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
  row << "," << i.error_frames << "," << i.bad_lines << "," << i.resyncs << "," << i.provisional_samples << ","
      << (s.seq_provisional ? 1 : 0) << "," << i.bad_values << "," << i.mixed_samples << "," << i.counter_wrap_suspects
      << ",";
  if (clock.ready() && clock.spanS() > 0.0) row << std::setprecision(4) << std::fixed << clock.rateError() * 1e6;
  row << "," << clock.resyncs();
  std::cout << row.str() << "\n" << std::flush;
}

void monitor(const ImuArgs& args) {
  const std::unique_ptr<bench::ImuLink> imu = open(args);
  const auto opened = std::chrono::steady_clock::now();
  const std::uint64_t every =
      args.every > 0 ? args.every : static_cast<std::uint64_t>(std::max(1.0, std::round(imu->sampleRate())));
  std::cout << kMonitorHeader << "\n";
  est::ImuSample s, last;
  std::uint64_t n = 0;
  bool printed_last = true;
  bench::ImuClockEstimator clock(imu->sampleRate());
  while (args.count == 0 || n < args.count) {
    const hal::ReadStatus st = imu->read(s, args.timeout_s);
    if (st == hal::ReadStatus::kEndOfStream) break;
    if (st == hal::ReadStatus::kTimeout) throwSilent(args, *imu);
    ++n;
    last = s;
    if (const std::optional<std::string> resync = clock.add(s.seq, s.host_t)) {
      std::cerr << "nfbench imu: " << *resync << "\n";
    }
    printed_last = n % every == 0;
    if (printed_last) printRow(s, *imu, clock);
  }
  if (n > 0 && !printed_last) printRow(last, *imu, clock);  // the counters at the end
  std::cout << std::flush;
  requireSomeSample(args, *imu, n, opened);
  requireSamples(n, args, *imu);
}

std::atomic<bool> g_stop_recording{false};

extern "C" void onStopRecording(int) {
  // First signal: end the recording and keep it. A second one gets the default action (the
  // temporary file is then left behind, named after FILE).
  g_stop_recording.store(true);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGHUP, SIG_DFL);
}

// The stop signals during a recording, restored to the default however record() ends. Without
// SA_RESTART: a read blocked on a quiet pipe (candump:-, a FIFO) returns, so the stop is not
// held up until the next line comes.
struct StopSignals {
  StopSignals() {
    g_stop_recording.store(false);
    struct sigaction action {};
    action.sa_handler = onStopRecording;
    sigemptyset(&action.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &action, nullptr);
  }
  ~StopSignals() {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, SIG_DFL);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
};

// FILE is written through input::OutputFile (docs/input-files.md "Output files"): the old file
// stays until the recording is complete. A device error or a timeout ends the recording early;
// what came before it is kept and the command says so, with a non-zero exit.
void record(const ImuArgs& args) {
  std::string dbc_path;
  const std::unique_ptr<bench::ImuLink> imu = open(args, &dbc_path);
  std::vector<input::InputRef> inputs{{args.profile, "--profile"}, {dbc_path, "--profile's dbc"}};
  if (args.connect.rfind("candump:", 0) == 0) inputs.push_back({args.connect.substr(8), "--connect candump:"});
  if (args.connect.rfind("slcan:", 0) == 0) inputs.push_back({args.connect.substr(6), "--connect slcan:"});
  input::OutputFile output(args.out, "FILE", inputs);
  const auto opened = std::chrono::steady_clock::now();
  bench::ImuFileMetadata meta;
  meta.rate_hz = imu->sampleRate();
  meta.profile = est::TableProfile::kStatic;
  const StopSignals signals;
  std::uint64_t n = 0;
  std::string dropout;  // the device's error that ended the recording early, in operator words
  try {
    bench::ImuFileWriter writer(output.stream(), meta, output.name());
    est::ImuSample s;
    while ((args.count == 0 || n < args.count) && !g_stop_recording.load()) {
      hal::ReadStatus st = hal::ReadStatus::kEndOfStream;
      try {
        st = imu->read(s, args.timeout_s);
        if (st == hal::ReadStatus::kTimeout && !g_stop_recording.load()) throwSilent(args, *imu);
      } catch (const hal::HalError& e) {
        // A read the stop signal interrupted (EINTR, a line cut short) is the stop, not a dropout.
        if (!g_stop_recording.load())
          dropout = bench::explainDeviceError(e, {bench::DeviceRole::kImu, "read"}).oneLine();
        break;
      } catch (const OperatorError& e) {
        dropout = e.what();
        break;
      }
      if (st != hal::ReadStatus::kSample) break;
      writer.write(s);
      ++n;
    }
  } catch (const bench::ImuFileError&) {
    output.throwIfFailed();  // the errno of a failed write (a full disk) says more
    throw;
  }
  if (!dropout.empty() && n == 0) throw OperatorError(dropout + "; nothing recorded, " + args.out + " not written");
  if (g_stop_recording.load() && n == 0) {
    throw CommandExit(kExitInterrupted, "interrupted: nothing recorded, " + args.out + " not written");
  }
  requireSomeSample(args, *imu, n, opened);  // a live link that gave nothing usable
  requireSamples(n, args, *imu);             // a wrong profile: nothing decoded, the unknown frames summarised
  output.commit();
  const hal::ImuIntegrity i = imu->integrity();
  std::ostringstream counts;
  counts << "dropped " << i.dropped_samples << ", incomplete " << i.incomplete_samples << ", crc errors "
         << i.crc_errors;
  if (!dropout.empty()) {
    throw OperatorError(dropout + "; the recording is partial: " + output.name() + " holds the " + std::to_string(n) +
                        " samples before it (" + counts.str() + ")");
  }
  if (g_stop_recording.load()) {
    throw CommandExit(kExitInterrupted, "interrupted: the recording is partial: " + output.name() + " holds " +
                                            std::to_string(n) + " samples (" + counts.str() + ")");
  }
  std::cerr << "nfbench imu: recorded " << n << " samples to " << output.name() << " (" << counts.str() << ")\n";
}

}  // namespace

void addImuCommand(CLI::App& app) {
  auto args = std::make_shared<ImuArgs>();
  CLI::App* cmd = app.add_subcommand("imu", "Read a CAN IMU (native protocol or an IMU profile): monitor, record");
  cmd->require_subcommand(1);
  cmd->fallthrough();
  cmd->footer(
      "A device error is one line: what happened in operator words, then the driver's own message in parentheses "
      "(" +
      bench::docRef("docs/desktop-app.md") + " \"Hardware messages\").");
  cmd->add_option("--connect", args->connect,
                  "socketcan:INTERFACE, slcan:tcp://HOST:PORT, slcan:DEVICE or candump:FILE")
      ->required();
  cmd->add_option("--profile", args->profile,
                  "IMU profile JSON (" + bench::docRef("docs/imu-profiles.md") + "); default: the native protocol");
  cmd->add_option("--rate", args->rate_hz,
                  "sample rate [Hz] (default: the profile's, or 100; with --profile it must be the profile's)");
  cmd->add_option("--bitrate", args->bitrate, "SLCAN bit rate")->capture_default_str();
  cmd->add_option("--timeout", args->timeout_s, "seconds without a sample that end the command with an error")
      ->capture_default_str();
  cmd->add_option("--count", args->count, "stop after this many samples (0: at the end of the stream)")
      ->capture_default_str();

  CLI::App* mon = cmd->add_subcommand(
      "monitor",
      "print decoded samples, the integrity counters and the IMU clock's rate error against the host's [ppm] (CSV)");
  mon->add_option("--every", args->every, "print every Nth sample (default: once per second of samples)");
  mon->callback([args] {
    requireRange("--timeout", args->timeout_s, 0.001, 3600.0);
    inOperatorWords(bench::DeviceRole::kImu, "read", [&] { monitor(*args); });
  });
  CLI::App* rec = cmd->add_subcommand("record", "write the samples to an IMU file (nfbench-imu-1)");
  rec->add_option("FILE", args->out, "output file, '-' for stdout (written whole or kept up to a dropout)")->required();
  rec->callback([args] {
    requireRange("--timeout", args->timeout_s, 0.001, 3600.0);
    inOperatorWords(bench::DeviceRole::kImu, "read", [&] { record(*args); });
  });
}

}  // namespace nf::app
