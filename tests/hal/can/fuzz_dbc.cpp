// libFuzzer target (NF_BUILD_FUZZ): any bytes as DBC text. The reader must accept them or refuse
// them with its own one-line "fuzz.dbc:LINE: ..." error; an accepted database must decode and
// encode a frame with every message without touching memory outside the frame, and every
// signal's raw bits must read back as written.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "nf/hal/can/dbc.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nf::hal::can::dbc;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Database db;
  try {
    db = parseDbc(text, "fuzz.dbc");
  } catch (const DbcError& e) {
    const std::string what = e.what();
    if (what.rfind("fuzz.dbc:", 0) != 0 || what.find('\n') != std::string::npos) std::abort();
    return 0;
  }
  std::vector<double> physical;
  for (const Message& m : db.messages()) {
    if (m.dlc > kMaxPayloadBytes) std::abort();
    if (db.find(m.id, m.extended) != &m || db.findByName(m.name) != &m) std::abort();
    // Exactly dlc bytes on the heap, so that ASan sees any read or write past the frame.
    std::vector<std::uint8_t> frame(data, data + std::min<std::size_t>(size, m.dlc));
    frame.resize(m.dlc, 0xA5);
    physical.resize(m.signal_list.size());
    m.decodeAll(frame.data(), frame.size(), physical.data());
    for (std::size_t i = 0; i < m.signal_list.size(); ++i) {
      const Signal& s = m.signal_list[i];
      if (s.bytesNeeded() > m.dlc) std::abort();
      const std::uint64_t raw = s.extractRaw(frame.data(), frame.size());
      std::vector<std::uint8_t> copy = frame;
      s.insertRaw(raw, copy.data(), copy.size());
      if (copy != frame) std::abort();  // writing back what was read changes nothing
      const std::uint64_t encoded = s.encodeRaw(physical[i]);
      s.insertRaw(encoded, copy.data(), copy.size());
      if (s.extractRaw(copy.data(), copy.size()) != encoded) std::abort();
      // A short frame: never read beyond it.
      std::vector<std::uint8_t> half(frame.begin(), frame.begin() + long(frame.size() / 2));
      (void)s.extractRaw(half.data(), half.size());
      (void)s.decode(half.data(), half.size());
    }
  }
  return 0;
}
