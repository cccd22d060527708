#include "nf/hal/modbus/modbus_url.h"

#include <sstream>

#include "nf/hal/hal_error.h"

namespace nf::hal::modbus {
namespace {

constexpr const char* kForms = "expected tcp://HOST:PORT or rtu:DEVICE?baud=N&parity=N&unit=1";

[[noreturn]] void urlError(const std::string& url, const std::string& why) {
  throw HalError(HalErrorKind::kConfig, "url '" + url + "': " + why + " (" + kForms + ")");
}

int parseInt(const std::string& url, const std::string& key, const std::string& text, int lo, int hi) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) urlError(url, key + " '" + text + "' is not an integer");
  if (v < lo || v > hi) {
    urlError(url, key + " " + text + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

}  // namespace

ModbusUrl ModbusUrl::parse(const std::string& url) {
  ModbusUrl u;
  std::string rest;
  const std::string tcp = "tcp://";
  const std::string rtu = "rtu:";
  if (url.compare(0, tcp.size(), tcp) == 0) {
    u.transport = Transport::kTcp;
    rest = url.substr(tcp.size());
  } else if (url.compare(0, rtu.size(), rtu) == 0) {
    u.transport = Transport::kRtu;
    rest = url.substr(rtu.size());
  } else {
    urlError(url, "unknown scheme");
  }
  std::string query;
  if (const auto q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  if (u.transport == Transport::kTcp) {
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos) {
      u.host = rest;
    } else {
      u.host = rest.substr(0, colon);
      u.port = parseInt(url, "port", rest.substr(colon + 1), 1, 65535);
    }
    if (u.host.empty()) urlError(url, "missing host");
  } else {
    u.device = rest;
    if (u.device.empty()) urlError(url, "missing device");
  }
  std::stringstream items(query);
  std::string item;
  while (!query.empty() && std::getline(items, item, '&')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) urlError(url, "'" + item + "' is not KEY=VALUE");
    const std::string key = item.substr(0, eq);
    const std::string value = item.substr(eq + 1);
    if (key == "unit") {
      u.unit = parseInt(url, "unit", value, 1, 247);
    } else if (u.transport == Transport::kRtu && key == "baud") {
      u.baud = parseInt(url, "baud", value, 50, 4000000);
    } else if (u.transport == Transport::kRtu && key == "parity") {
      if (value != "N" && value != "E" && value != "O") urlError(url, "parity '" + value + "' is not N, E or O");
      u.parity = value[0];
    } else if (u.transport == Transport::kRtu && key == "data") {
      u.data_bits = parseInt(url, "data", value, 5, 8);
    } else if (u.transport == Transport::kRtu && key == "stop") {
      u.stop_bits = parseInt(url, "stop", value, 1, 2);
    } else {
      urlError(url, "unknown option '" + key + "'");
    }
  }
  return u;
}

std::string ModbusUrl::toString() const {
  std::ostringstream s;
  if (transport == Transport::kTcp) {
    s << "tcp://" << host << ":" << port;
  } else {
    s << "rtu:" << device << "?baud=" << baud << "&parity=" << parity;
    if (data_bits != 8) s << "&data=" << data_bits;
    if (stop_bits != 1) s << "&stop=" << stop_bits;
  }
  if (unit) s << (transport == Transport::kTcp ? "?" : "&") << "unit=" << *unit;
  return s.str();
}

}  // namespace nf::hal::modbus
