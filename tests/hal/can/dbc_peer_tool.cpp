// Our DBC reader behind a line protocol, for peer_dbc_canmatrix.py. Usage: dbc_peer_tool FILE.dbc,
// then one command per line on stdin, one answer line each on stdout:
//   describe                          -> "M <id hex> <extended 0|1> <dlc> <name> <signal>[/<mN>|/M] ..."
//                                        per message
//   decode <id hex> <0|1> <hex bytes> -> "<signal>=<physical> ..." for the signals the frame carries
//   encode <id hex> <0|1> <signal>=<physical> ... -> the frame's dlc bytes in hex (unset bits 0)
// Any error prints "error: ..." and exits 1.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "nf/hal/can/dbc.h"

namespace {

using nf::hal::can::dbc::Database;
using nf::hal::can::dbc::Message;
using nf::hal::can::dbc::MuxRole;
using nf::hal::can::dbc::Signal;

[[noreturn]] void die(const std::string& what) {
  std::cout << "error: " << what << std::endl;
  std::exit(1);
}

const Message& message(const Database& db, std::istringstream& in) {
  std::string id_hex;
  int extended = 0;
  if (!(in >> id_hex >> extended)) die("expected <id hex> <0|1>");
  const Message* m = db.find(static_cast<std::uint32_t>(std::stoul(id_hex, nullptr, 16)), extended != 0);
  if (m == nullptr) die("no message " + id_hex);
  return *m;
}

std::string hex(const std::vector<std::uint8_t>& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

std::string number(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) die("usage: dbc_peer_tool FILE.dbc < commands");
  Database db;
  try {
    db = nf::hal::can::dbc::loadDbcFile(argv[1]);
  } catch (const nf::hal::can::dbc::DbcError& e) {
    die(e.what());
  }
  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream in(line);
    std::string command;
    in >> command;
    if (command == "describe") {
      for (const Message& m : db.messages()) {
        std::ostringstream out;
        out << "M " << std::hex << m.id << std::dec << " " << int(m.extended) << " " << m.dlc << " " << m.name;
        for (const Signal& s : m.signal_list) {
          out << " " << s.name;
          if (s.mux_role == MuxRole::kMultiplexor) out << "/M";
          if (s.mux_role == MuxRole::kMultiplexed) out << "/m" << s.mux_value;
        }
        std::cout << out.str() << "\n";
      }
    } else if (command == "decode") {
      const Message& m = message(db, in);
      std::string data_hex;
      in >> data_hex;
      std::vector<std::uint8_t> data;
      for (std::size_t i = 0; i + 1 < data_hex.size(); i += 2) {
        data.push_back(static_cast<std::uint8_t>(std::stoul(data_hex.substr(i, 2), nullptr, 16)));
      }
      std::string out;
      for (const Signal& s : m.signal_list) {
        if (!m.isPresent(s, data.data(), data.size())) continue;
        out += (out.empty() ? "" : " ") + s.name + "=" + number(s.decode(data.data(), data.size()));
      }
      std::cout << (out.empty() ? "-" : out) << "\n";
    } else if (command == "encode") {
      const Message& m = message(db, in);
      std::vector<std::uint8_t> data(m.dlc, 0);
      std::string assignment;
      while (in >> assignment) {
        const std::size_t eq = assignment.find('=');
        if (eq == std::string::npos) die("expected <signal>=<value>, got " + assignment);
        const Signal* s = m.findSignal(assignment.substr(0, eq));
        if (s == nullptr) die("no signal " + assignment.substr(0, eq) + " in " + m.name);
        s->encode(std::strtod(assignment.c_str() + eq + 1, nullptr), data.data(), data.size());
      }
      std::cout << hex(data) << "\n";
    } else if (!command.empty()) {
      die("unknown command " + command);
    }
  }
  return 0;
}
