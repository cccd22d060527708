// Which device an address reaches, as the ownership locks key it (docs/device-urls.md "One device,
// one key"): the spellings of one endpoint give one key, other endpoints other keys. Checked
// against the kernel's own answers (a listening socket, a device node's numbers, an interface
// index), not against the function's formula.
#include <gtest/gtest.h>

#include <net/if.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "nf/hal/device_key.h"
#include "nf/hal/device_url.h"

namespace nf::hal {
namespace {

std::vector<std::string> keys(const std::string& url) {
  return modbusDeviceKeys(ModbusUrl::parse(url));
}

TEST(DeviceKey, EverySpellingOfThisHostsEndpointIsOneKey) {
  const std::vector<std::string> one = {"tcp:local:5020"};
  for (const std::string url :
       {"tcp://127.0.0.1:5020", "tcp://localhost:5020", "tcp://127.1:5020", "tcp://0:5020", "tcp://0.0.0.0:5020",
        "tcp://127.0.0.2:5020", "tcp://::1:5020", "tcp://[::1]:5020", "tcp://::ffff:127.0.0.1:5020",
        "tcp://127.0.0.1:5020?unit=1", "tcp://127.0.0.1:5020?unit=2", "tcp://LOCALHOST:5020"}) {
    EXPECT_EQ(keys(url), one) << url;
  }
}

TEST(DeviceKey, ThisHostsInterfaceAddressIsLocalToo) {
  // The host's own name resolves to an address of one of its interfaces (or loopback).
  char name[256] = {};
  ASSERT_EQ(gethostname(name, sizeof name - 1), 0);
  const std::vector<std::string> k = tcpEndpointKeys(name, 502);
  if (k.size() == 1 && k[0].rfind("tcp:name:", 0) == 0) GTEST_SKIP() << "the host name does not resolve here";
  for (const std::string& key : k) EXPECT_EQ(key, "tcp:local:502") << name;
}

TEST(DeviceKey, OtherPortsAndOtherAddressesAreOtherKeys) {
  EXPECT_EQ(keys("tcp://127.0.0.1:5021"), std::vector<std::string>{"tcp:local:5021"});
  EXPECT_EQ(keys("tcp://127.0.0.1"), std::vector<std::string>{"tcp:local:502"});  // Modbus/TCP's port
  // TEST-NET addresses (RFC 5737, RFC 3849): never this host's.
  EXPECT_EQ(keys("tcp://192.0.2.7:502"), std::vector<std::string>{"tcp:192.0.2.7:502"});
  EXPECT_EQ(keys("tcp://::ffff:192.0.2.7:502"), std::vector<std::string>{"tcp:192.0.2.7:502"});
  EXPECT_EQ(keys("tcp://2001:db8::7:502"), std::vector<std::string>{"tcp:[2001:db8::7]:502"});
  EXPECT_NE(keys("tcp://192.0.2.7:502"), keys("tcp://192.0.2.8:502"));
  // A name that does not resolve (.invalid, RFC 2606) keys on its text, in lower case.
  EXPECT_EQ(keys("tcp://Table.Invalid:502"), std::vector<std::string>{"tcp:name:table.invalid:502"});
}

TEST(DeviceKey, ADeviceNodeIsItsNumbersWhateverNamesIt) {
  struct stat st {};
  ASSERT_EQ(stat("/dev/null", &st), 0);
  const std::string expected = "char:" + std::to_string(major(st.st_rdev)) + ":" + std::to_string(minor(st.st_rdev));
  EXPECT_EQ(deviceFileKey("/dev/null"), expected);
  EXPECT_EQ(deviceFileKey("/dev/../dev/./null"), expected);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("nf_device_key_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::create_symlink("/dev/null", dir / "by-id-link");
  EXPECT_EQ(deviceFileKey((dir / "by-id-link").string()), expected);
  EXPECT_EQ(keys("rtu:" + (dir / "by-id-link").string() + "?baud=9600&unit=3"), std::vector<std::string>{expected});
  EXPECT_EQ(keys("rtu:/dev/null?unit=4"), std::vector<std::string>{expected});
  EXPECT_EQ(slcanDeviceKeys(SlcanPort::parse((dir / "by-id-link").string())), std::vector<std::string>{expected});
  EXPECT_NE(deviceFileKey("/dev/zero"), expected);
  // Not there (yet): its path, made absolute and normal.
  EXPECT_EQ(deviceFileKey((dir / "x" / ".." / "ttyGONE").string()), "path:" + (dir / "ttyGONE").string());
  std::filesystem::remove_all(dir);
}

TEST(DeviceKey, AnSlcanTcpAdapterKeysAsItsEndpoint) {
  EXPECT_EQ(slcanDeviceKeys(SlcanPort::parse("tcp://localhost:7000")), std::vector<std::string>{"tcp:local:7000"});
  EXPECT_EQ(slcanDeviceKeys(SlcanPort::parse("tcp://127.0.0.1:7000")), std::vector<std::string>{"tcp:local:7000"});
}

TEST(DeviceKey, ACanInterfaceIsItsIndex) {
  EXPECT_EQ(canInterfaceKey("lo"), "ifindex:" + std::to_string(if_nametoindex("lo")));
  EXPECT_EQ(canInterfaceKey("nfcan-none9"), "if:nfcan-none9");
}

}  // namespace
}  // namespace nf::hal
