// The profile decoder and encoder behind a line protocol, for peer_profile_canmatrix.py. Usage:
// profile_peer_tool PROFILE.json, then one command per line on stdin, one answer line each:
//   push <id hex> <0|1 extended> <hex bytes> -> "temperature=<°C> flags=<bit_flags>" of the status
//                                               after this frame, or "-" before any status
//   status <temperature_c> <bit_flags>       -> the status frame the encoder sends next,
//                                               "<id hex> <hex bytes>"
// Any error prints "error: ..." and exits 1.
#include <linux/can.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>

#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"

namespace {

[[noreturn]] void die(const std::string& what) {
  std::cout << "error: " << what << std::endl;
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace nf::hal::can;
  if (argc != 2) die("usage: profile_peer_tool PROFILE.json");
  ImuProfile profile;
  try {
    profile = loadImuProfile(argv[1]);
  } catch (const std::exception& e) {
    die(e.what());
  }
  ProfileDecoder decoder(profile);
  ProfileEncoder encoder(profile);
  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream in(line);
    std::string command;
    in >> command;
    if (command == "push") {
      std::string id_hex, bytes_hex;
      int extended = 0;
      if (!(in >> id_hex >> extended >> bytes_hex) || bytes_hex.size() % 2 != 0 ||
          bytes_hex.size() > 2 * CANFD_MAX_DLEN)
        die("expected push <id hex> <0|1> <hex bytes>");
      struct canfd_frame f {};
      f.can_id = static_cast<canid_t>(std::stoul(id_hex, nullptr, 16)) | (extended ? CAN_EFF_FLAG : 0u);
      f.len = static_cast<std::uint8_t>(bytes_hex.size() / 2);
      for (std::size_t i = 0; i < f.len; ++i)
        f.data[i] = static_cast<std::uint8_t>(std::stoul(bytes_hex.substr(2 * i, 2), nullptr, 16));
      decoder.pushFd(f, 0.0);
      const auto st = decoder.lastStatus();
      if (!st) {
        std::cout << "-\n";
      } else {
        char out[96];
        std::snprintf(out, sizeof out, "temperature=%.17g flags=%u", st->temperature_c, unsigned{st->bit_flags});
        std::cout << out << "\n";
      }
    } else if (command == "status") {
      nf::hal::ImuStatusReport st;
      unsigned flags = 0;
      if (!(in >> st.temperature_c >> flags)) die("expected status <temperature_c> <bit_flags>");
      st.bit_flags = static_cast<std::uint16_t>(flags);
      const auto f = encoder.encodeStatus(st);
      if (!f) die("the profile's status rides in a sample's message");
      std::string hex;
      char b[3];
      for (std::size_t i = 0; i < f->len; ++i) {
        std::snprintf(b, sizeof b, "%02x", f->data[i]);
        hex += b;
      }
      std::cout << std::hex << (f->can_id & CAN_EFF_MASK) << std::dec << " " << hex << "\n";
    } else {
      die("unknown command '" + command + "'");
    }
  }
  std::cout << std::flush;
  return 0;
}
