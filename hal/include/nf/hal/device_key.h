#pragma once
// Which device an address reaches, as the ownership locks key it (docs/device-urls.md "One device,
// one key"): every spelling of one turntable or one IMU link gives the same key, so two campaigns
// never drive one table because they wrote its address differently. Unlike device_url.h this does
// I/O: it resolves host names (getaddrinfo), lists this host's addresses (getifaddrs), and looks
// device files and CAN interfaces up (stat, if_nametoindex). It never fails: an address that
// cannot be resolved keys on its text, and opening it fails later with its own message.
#include <string>
#include <vector>

#include "nf/hal/device_url.h"

namespace nf::hal {

/// The keys of a TCP endpoint: one per address HOST resolves to, "tcp:ADDRESS:PORT" with the
/// address numeric ("10.0.0.5", "[fd00::5]"; an IPv4-mapped IPv6 address as IPv4). Every address
/// of this host (loopback, unspecified, its interfaces' addresses) is "local": a server listening
/// on all addresses answers on any of them. A name that does not resolve: "tcp:name:HOST:PORT".
std::vector<std::string> tcpEndpointKeys(const std::string& host, int port);

/// The key of a device file: "char:MAJOR:MINOR" (or "block:…") for a device node, whatever the
/// path or symlink that names it; "file:DEV:INODE" for anything else that exists; "path:REALPATH"
/// (or the text) for what does not.
std::string deviceFileKey(const std::string& path);

/// The keys of a Modbus turntable: its TCP endpoint, without the unit (a table directly on TCP
/// ignores the unit id, so two units may be one table), or the RTU serial line's device file (one
/// process at a time can use a serial line, whatever units are on it).
std::vector<std::string> modbusDeviceKeys(const ModbusUrl& url);

/// The keys of an SLCAN adapter: its TCP endpoint or its device file.
std::vector<std::string> slcanDeviceKeys(const SlcanPort& port);

/// The key of a SocketCAN interface: "ifindex:N" (the kernel's index, which an altname or a
/// rename leaves as it is), or "if:NAME" when there is no such interface now.
std::string canInterfaceKey(const std::string& name);

}  // namespace nf::hal
