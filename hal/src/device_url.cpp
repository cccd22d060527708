#include "nf/hal/device_url.h"

#include <cctype>
#include <cstdlib>
#include <sstream>

#include "nf/hal/hal_error.h"

namespace nf::hal {
namespace {

constexpr const char* kModbusForms =
    "expected tcp://HOST[:PORT][?unit=N] or rtu:DEVICE[?baud=N&parity=N|E|O&data_bits=7|8&stop_bits=1|2&unit=N]";
// Linux IFNAMSIZ (16) less the terminating NUL.
constexpr std::size_t kMaxInterfaceName = 15;

[[noreturn]] void refuse(const std::string& what, const std::string& why) {
  throw HalError(HalErrorKind::kConfig, what + ": " + why);
}

// A decimal integer in [lo, hi], the whole text; nothing else (no sign, no spaces, no hex).
bool integerIn(const std::string& text, long lo, long hi, int& out) {
  if (text.empty() || text.size() > 9) return false;
  for (char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  }
  const long v = std::strtol(text.c_str(), nullptr, 10);
  if (v < lo || v > hi) return false;
  out = static_cast<int>(v);
  return true;
}

int portOf(const std::string& what, const std::string& text, UrlUse use) {
  const int lo = use == UrlUse::kListen ? 0 : 1;
  int port = 0;
  if (!integerIn(text, lo, 65535, port)) {
    refuse(what, "port '" + text + "' is not an integer in [" + std::to_string(lo) + ", 65535]" +
                     (use == UrlUse::kConnect && text == "0" ? " (port 0, a free port, is only for listening)" : ""));
  }
  return port;
}

HostPort hostPort(const std::string& what, const std::string& text, UrlUse use, bool port_required) {
  HostPort hp;
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) {
    if (port_required) refuse(what, "missing :PORT");
    hp.host = text;
  } else {
    hp.host = text.substr(0, colon);
    hp.port = portOf(what, text.substr(colon + 1), use);
  }
  if (hp.host.empty()) refuse(what, "missing host");
  if (hp.host.find_first_of("/?&# ") != std::string::npos) refuse(what, "host '" + hp.host + "' is not a host name");
  return hp;
}

}  // namespace

HostPort parseHostPort(const std::string& text, UrlUse use) {
  return hostPort("address '" + text + "' (expected HOST:PORT)", text, use, true);
}

ModbusUrl ModbusUrl::parse(const std::string& url, UrlUse use) {
  const std::string what = "url '" + url + "'";
  const auto fail = [&](const std::string& why) { refuse(what, why + " (" + kModbusForms + ")"); };
  ModbusUrl u;
  std::string rest;
  if (url.rfind("tcp://", 0) == 0) {
    u.transport = Transport::kTcp;
    rest = url.substr(6);
  } else if (url.rfind("rtu:", 0) == 0) {
    if (use == UrlUse::kListen) fail("a simulated turntable listens on tcp://HOST:PORT only");
    u.transport = Transport::kRtu;
    rest = url.substr(4);
  } else {
    fail("unknown scheme");
  }
  std::string query;
  bool has_query = false;
  if (const auto q = rest.find('?'); q != std::string::npos) {
    has_query = true;
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  if (u.transport == Transport::kTcp) {
    const HostPort hp = hostPort(what, rest, use, use == UrlUse::kListen);
    u.host = hp.host;
    if (rest.find(':') != std::string::npos) u.port = hp.port;
  } else {
    u.device = rest;
    if (u.device.empty()) fail("missing serial device");
  }
  if (has_query && query.empty()) fail("empty query after '?'");
  std::stringstream items(query);
  std::string item;
  while (has_query && std::getline(items, item, '&')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) fail("'" + item + "' is not KEY=VALUE");
    const std::string key = item.substr(0, eq);
    const std::string value = item.substr(eq + 1);
    int n = 0;
    if (key == "unit") {
      if (!integerIn(value, kMinUnit, kMaxUnit, n)) fail("unit '" + value + "' is not an integer in [1, 247]");
      u.unit = n;
    } else if (u.transport == Transport::kRtu && key == "baud") {
      if (!integerIn(value, kMinBaud, kMaxBaud, n)) fail("baud '" + value + "' is not an integer in [300, 4000000]");
      u.baud = n;
    } else if (u.transport == Transport::kRtu && key == "parity") {
      if (value != "N" && value != "E" && value != "O") fail("parity '" + value + "' is not one of N, E, O");
      u.parity = value[0];
    } else if (u.transport == Transport::kRtu && key == "data_bits") {
      if (value != "7" && value != "8") fail("data_bits '" + value + "' is not one of 7, 8");
      u.data_bits = value[0] - '0';
    } else if (u.transport == Transport::kRtu && key == "stop_bits") {
      if (value != "1" && value != "2") fail("stop_bits '" + value + "' is not one of 1, 2");
      u.stop_bits = value[0] - '0';
    } else {
      fail("unknown query key '" + key +
           "' (known: " + (u.transport == Transport::kTcp ? "unit" : "baud, parity, data_bits, stop_bits, unit") + ")");
    }
  }
  return u;
}

std::string ModbusUrl::toString() const {
  std::ostringstream s;
  if (transport == Transport::kTcp) {
    s << "tcp://" << host << ":" << port;
    if (unit) s << "?unit=" << *unit;
  } else {
    s << "rtu:" << device << "?baud=" << baud << "&parity=" << parity << "&data_bits=" << data_bits
      << "&stop_bits=" << stop_bits;
    if (unit) s << "&unit=" << *unit;
  }
  return s.str();
}

SlcanPort SlcanPort::parse(const std::string& where) {
  const std::string what = "SLCAN port '" + where + "'";
  SlcanPort p;
  if (where.rfind("tcp://", 0) == 0) {
    p.tcp = true;
    p.address = hostPort(what + " (expected tcp://HOST:PORT)", where.substr(6), UrlUse::kConnect, true);
    return p;
  }
  if (where.find("://") != std::string::npos)
    refuse(what, "unknown scheme (expected tcp://HOST:PORT or a serial device)");
  if (where.empty()) refuse(what, "empty (expected tcp://HOST:PORT or a serial device)");
  p.device = where;
  return p;
}

std::optional<int> slcanBitrateCode(int bitrate) {
  for (int i = 0; i < static_cast<int>(sizeof kSlcanBitrates / sizeof kSlcanBitrates[0]); ++i) {
    if (kSlcanBitrates[i] == bitrate) return i;
  }
  return std::nullopt;
}

void checkSlcanBitrate(int bitrate) {
  if (slcanBitrateCode(bitrate)) return;
  std::string list;
  for (int r : kSlcanBitrates) list += (list.empty() ? "" : ", ") + std::to_string(r);
  refuse("SLCAN bitrate " + std::to_string(bitrate), "not one of " + list);
}

void checkCanInterface(const std::string& name) {
  const std::string what = "CAN interface '" + name + "'";
  if (name.empty() || name.size() > kMaxInterfaceName) {
    refuse(what, "name must be 1-" + std::to_string(kMaxInterfaceName) + " characters");
  }
  if (name == "." || name == "..") refuse(what, "not a name");
  for (char c : name) {
    if (c == '/' || c == ':' || std::isspace(static_cast<unsigned char>(c))) {
      refuse(what, "a name has no '/', ':' or white space");
    }
  }
}

}  // namespace nf::hal
