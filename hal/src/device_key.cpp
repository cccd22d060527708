#include "nf/hal/device_key.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/types.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>

namespace nf::hal {
namespace {

constexpr const char* kLocal = "local";

// A numeric address, with an IPv4-mapped IPv6 address (::ffff:a.b.c.d, RFC 4291 §2.5.5.2) as the
// IPv4 address it is, and whether it is one of this host's own without asking the interfaces:
// loopback (127.0.0.0/8, ::1) or unspecified (0.0.0.0, ::; Linux connects those to this host).
struct Address {
  std::string text;
  bool local = false;
};

Address numeric(const sockaddr* sa) {
  Address out;
  char buf[INET6_ADDRSTRLEN] = {};
  if (sa->sa_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(sa);
    const std::uint32_t a = ntohl(in->sin_addr.s_addr);
    inet_ntop(AF_INET, &in->sin_addr, buf, sizeof buf);
    out.text = buf;
    out.local = (a >> 24) == 127 || a == 0;
    return out;
  }
  if (sa->sa_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(sa);
    if (IN6_IS_ADDR_V4MAPPED(&in6->sin6_addr)) {
      sockaddr_in v4{};
      v4.sin_family = AF_INET;
      std::memcpy(&v4.sin_addr, in6->sin6_addr.s6_addr + 12, 4);
      return numeric(reinterpret_cast<const sockaddr*>(&v4));
    }
    inet_ntop(AF_INET6, &in6->sin6_addr, buf, sizeof buf);
    out.text = std::string("[") + buf + "]";
    out.local = IN6_IS_ADDR_LOOPBACK(&in6->sin6_addr) || IN6_IS_ADDR_UNSPECIFIED(&in6->sin6_addr);
    return out;
  }
  return out;
}

// This host's interface addresses: a server listening on all addresses answers on each.
std::set<std::string> ownAddresses() {
  std::set<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* i = list; i; i = i->ifa_next) {
    if (i->ifa_addr && (i->ifa_addr->sa_family == AF_INET || i->ifa_addr->sa_family == AF_INET6)) {
      out.insert(numeric(i->ifa_addr).text);
    }
  }
  freeifaddrs(list);
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::vector<std::string> tcpEndpointKeys(const std::string& host_text, int port) {
  const std::string port_text = std::to_string(port);
  // "[::1]" as a URL writes it; getaddrinfo takes the address without the brackets.
  const bool bracketed = host_text.size() > 2 && host_text.front() == '[' && host_text.back() == ']';
  const std::string host = bracketed ? host_text.substr(1, host_text.size() - 2) : host_text;
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  // The resolver libmodbus's modbus_new_tcp_pi and the SLCAN client use: what they connect to.
  if (getaddrinfo(host.c_str(), port_text.c_str(), &hints, &res) != 0 || res == nullptr) {
    return {"tcp:name:" + lower(host) + ":" + port_text};
  }
  const std::set<std::string> own = ownAddresses();
  std::vector<std::string> out;
  for (const addrinfo* ai = res; ai; ai = ai->ai_next) {
    const Address a = numeric(ai->ai_addr);
    if (a.text.empty()) continue;
    const std::string key = "tcp:" + (a.local || own.count(a.text) ? std::string(kLocal) : a.text) + ":" + port_text;
    if (std::find(out.begin(), out.end(), key) == out.end()) out.push_back(key);
  }
  freeaddrinfo(res);
  if (out.empty()) out.push_back("tcp:name:" + lower(host) + ":" + port_text);
  return out;
}

std::string deviceFileKey(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    // A device node is the device whatever names it: /dev/ttyUSB0, /dev/serial/by-id/…, a second
    // node made with mknod.
    if (S_ISCHR(st.st_mode))
      return "char:" + std::to_string(major(st.st_rdev)) + ":" + std::to_string(minor(st.st_rdev));
    if (S_ISBLK(st.st_mode))
      return "block:" + std::to_string(major(st.st_rdev)) + ":" + std::to_string(minor(st.st_rdev));
    return "file:" + std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  }
  std::error_code ec;
  const std::filesystem::path real = std::filesystem::weakly_canonical(path, ec);
  return "path:" + (ec ? path : real.string());
}

std::vector<std::string> modbusDeviceKeys(const ModbusUrl& url) {
  if (url.transport == ModbusUrl::Transport::kTcp) return tcpEndpointKeys(url.host, url.port);
  return {deviceFileKey(url.device)};
}

std::vector<std::string> slcanDeviceKeys(const SlcanPort& port) {
  if (port.tcp) return tcpEndpointKeys(port.address.host, port.address.port);
  return {deviceFileKey(port.device)};
}

std::string canInterfaceKey(const std::string& name) {
  const unsigned index = if_nametoindex(name.c_str());
  if (index == 0) return "if:" + name;
  return "ifindex:" + std::to_string(index);
}

}  // namespace nf::hal
