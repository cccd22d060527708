// The DBC reader (docs/dbc.md) against results it does not compute itself: frames of the native
// codec (a second decoder of docs/nfbench-imu.dbc's layout), byte patterns written by hand from
// the DBC bit-numbering convention, IEEE 754 encodings from the standard, and the line numbers
// of deliberately broken files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <vector>

#include "nf/hal/can/codec.h"
#include "nf/hal/can/dbc.h"

namespace nf::hal::can::dbc {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

const std::string kSourceDir = NF_SOURCE_DIR;
const std::vector<std::string> kShippedDbcs = {
    kSourceDir + "/docs/nfbench-imu.dbc",
    kSourceDir + "/examples/imu-profiles/j1939-imu.dbc",
    kSourceDir + "/examples/imu-profiles/float-imu.dbc",
};

// Joins lines with '\n', so that the i-th string (from 0) is on line i + 1 of the text.
std::string lines(std::initializer_list<const char*> text) {
  std::string out;
  for (const char* line : text) out += std::string(line) + "\n";
  return out;
}

// The what() of the DbcError the text is refused with, or "(accepted)".
std::string refusal(const std::string& text) {
  try {
    parseDbc(text, "t.dbc");
  } catch (const DbcError& e) {
    return e.what();
  }
  return "(accepted)";
}

void expectRefusedAt(const std::string& text, int line, const std::string& phrase) {
  const std::string what = refusal(text);
  const std::string prefix = "t.dbc:" + std::to_string(line) + ": ";
  EXPECT_EQ(what.compare(0, prefix.size(), prefix), 0) << "expected line " << line << ": " << what;
  EXPECT_NE(what.find(phrase), std::string::npos) << "expected '" << phrase << "': " << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

// A one-signal message "S" of `dlc` bytes with the layout "start|length@order sign".
Database oneSignal(const std::string& layout, std::size_t dlc, const char* valtype = nullptr) {
  std::string text = "BO_ 1 M: " + std::to_string(dlc) + " A\n SG_ S : " + layout + " (1,0) [0|0] \"\" B\n";
  if (valtype != nullptr) text += std::string("SIG_VALTYPE_ 1 S : ") + valtype + ";\n";
  return parseDbc(text, "layout.dbc");
}

// ---------------------------------------------------------------------------------------------
// docs/nfbench-imu.dbc against the native codec

TEST(DbcNfbenchImu, DataFramesDecodeToTheCodecsValues) {
  const Database db = loadDbcFile(kShippedDbcs[0]);
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<std::int32_t> raw_dist(std::numeric_limits<std::int32_t>::min(),
                                                       std::numeric_limits<std::int32_t>::max());
  const char* value_names[kFramesPerSample] = {"DthetaX", "DthetaY", "DthetaZ", "DvX", "DvY", "DvZ"};
  for (int trial = 0; trial < 2000; ++trial) {
    const unsigned index = unsigned(trial) % kFramesPerSample;
    std::int32_t raw = raw_dist(rng);
    if (trial < 12)
      raw = trial < 6 ? std::numeric_limits<std::int32_t>::min() : std::numeric_limits<std::int32_t>::max();
    const auto counter = static_cast<std::uint16_t>(rng());
    const auto rolling = static_cast<std::uint8_t>(rng() % 16);
    const struct can_frame frame = makeDataFrame(index, raw, counter, rolling);
    DecodedFrame codec;
    ASSERT_EQ(decodeFrame(frame, codec), DecodeError::kNone);

    const Message* m = db.find(frame.can_id, false);
    ASSERT_NE(m, nullptr) << frame.can_id;
    EXPECT_EQ(m->dlc, frame.len);
    const double lsb = index < 3 ? kDthetaLsb : kDvLsb;
    const double value = m->findSignal(value_names[index])->decode(frame.data, frame.len);
    EXPECT_NEAR(value, codec.raw * lsb, 1e-15 * std::abs(codec.raw * lsb) + 1e-300) << value_names[index];
    EXPECT_EQ(m->findSignal("SampleCounter")->decode(frame.data, frame.len), codec.counter16);
    EXPECT_EQ(m->findSignal("RollingCounter")->decode(frame.data, frame.len), codec.rolling);
    EXPECT_EQ(m->findSignal("Crc")->decode(frame.data, frame.len), frameCrc(frame.can_id, frame.data));
  }
}

TEST(DbcNfbenchImu, StatusFramesDecodeToTheCodecsValues) {
  const Database db = loadDbcFile(kShippedDbcs[0]);
  const Message* m = db.find(kIdStatus, false);
  ASSERT_NE(m, nullptr);
  const char* flag_names[] = {"BitGyroFault",      "BitAccelFault",    "BitTemperatureRange", "BitGyroSaturated",
                              "BitAccelSaturated", "BitSupplyVoltage", "BitStartup"};
  std::mt19937 rng(7);
  for (int trial = 0; trial < 1000; ++trial) {
    ImuStatusReport status;
    status.sample_counter = static_cast<std::uint32_t>(rng());
    status.temperature_c = (int(rng() % 4096) - 2048) * kTemperatureLsbC;  // every int12 value
    status.bit_flags = static_cast<std::uint16_t>(rng() % 128);
    const struct can_frame frame = makeStatusFrame(status, static_cast<std::uint8_t>(trial % 16));
    DecodedFrame codec;
    ASSERT_EQ(decodeFrame(frame, codec), DecodeError::kNone);
    EXPECT_EQ(m->findSignal("StatusSampleCounter")->decode(frame.data, frame.len), codec.status.sample_counter);
    EXPECT_EQ(m->findSignal("Temperature")->decode(frame.data, frame.len), codec.status.temperature_c);
    for (unsigned bit = 0; bit < 7; ++bit) {
      EXPECT_EQ(m->findSignal(flag_names[bit])->decode(frame.data, frame.len), (codec.status.bit_flags >> bit) & 1)
          << flag_names[bit];
    }
  }
}

TEST(DbcNfbenchImu, CommentsAndValueDescriptionsAreRead) {
  const Database db = loadDbcFile(kShippedDbcs[0]);
  EXPECT_EQ(db.version(), "nfbench-imu 1 (docs/can-imu-protocol.md)");
  EXPECT_EQ(db.nodes(), (std::vector<std::string>{"NFIMU", "BENCH"}));
  ASSERT_EQ(db.messages().size(), 7u);
  const Message* status = db.findByName("IMU_STATUS");
  ASSERT_NE(status, nullptr);
  EXPECT_EQ(status->id, kIdStatus);
  EXPECT_EQ(status->transmitter, "NFIMU");
  EXPECT_EQ(status->comment.rfind("Status, once per second", 0), 0u);
  const Signal* startup = status->findSignal("BitStartup");
  ASSERT_NE(startup, nullptr);
  using Values = std::vector<std::pair<std::int64_t, std::string>>;
  EXPECT_EQ(startup->value_descriptions, (Values{{0, "Ready"}, {1, "Settling"}}));
  EXPECT_EQ(status->findSignal("Temperature")->unit, "degC");
  EXPECT_EQ(status->findSignal("Temperature")->receivers, (std::vector<std::string>{"BENCH"}));
  EXPECT_NE(db.find(0x101, false)->findSignal("Crc")->comment.find("CRC-8 SAE J1850"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Bit layouts written by hand from the DBC convention: bit b of a frame is bit b % 8 (0 = least
// significant) of byte b / 8. Intel (@1) signals start at their LSB and run up through the
// bytes; Motorola (@0) signals start at their MSB and run down within a byte, then on from bit 7
// of the next byte (start bits 7, 6, .., 0, 15, 14, .. : the "sawtooth").

struct LayoutCase {
  const char* layout;
  std::size_t dlc;
  std::uint64_t raw;
  Bytes bytes;
};

const LayoutCase kLayoutCases[] = {
    // 12-bit Motorola from bit 7: byte 0 holds value bits 11..4, bits 7..4 of byte 1 bits 3..0.
    {"7|12@0+", 8, 0xABC, {0xAB, 0xC0, 0, 0, 0, 0, 0, 0}},
    // From bit 3: bits 3..0 of byte 0 are value bits 11..8, byte 1 bits 7..0.
    {"3|12@0+", 8, 0xABC, {0x0A, 0xBC, 0, 0, 0, 0, 0, 0}},
    // A 2-bit Motorola signal from bit 0: MSB in bit 0 of byte 0, LSB in bit 7 of byte 1.
    {"0|2@0+", 8, 0x1, {0x00, 0x80, 0, 0, 0, 0, 0, 0}},
    {"0|2@0+", 8, 0x2, {0x01, 0x00, 0, 0, 0, 0, 0, 0}},
    // 10 bits from bit 13 (bit 5 of byte 1): byte 1 bits 5..0 = value bits 9..4 (0x3A5 >> 4 =
    // 0x3A), byte 2 bits 7..4 = value bits 3..0 (0x5).
    {"13|10@0+", 8, 0x3A5, {0, 0x3A, 0x50, 0, 0, 0, 0, 0}},
    // Big-endian 16 and 32 bits on byte boundaries.
    {"7|16@0+", 8, 0x1234, {0x12, 0x34, 0, 0, 0, 0, 0, 0}},
    {"39|32@0+", 8, 0x11223344, {0, 0, 0, 0, 0x11, 0x22, 0x33, 0x44}},
    {"7|64@0+", 8, 0x0102030405060708, {1, 2, 3, 4, 5, 6, 7, 8}},
    // 64 bits from bit 3 span nine bytes: the top nibble in byte 0's low half, the bottom one in
    // byte 8's high half.
    {"3|64@0+", 12, 0xF123456789ABCDEF, {0x0F, 0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC, 0xDE, 0xF0, 0, 0, 0}},
    // Intel: 12 bits from bit 0 are byte 0 = bits 7..0, the low half of byte 1 = bits 11..8.
    {"0|12@1+", 8, 0xABC, {0xBC, 0x0A, 0, 0, 0, 0, 0, 0}},
    // From bit 4: the high half of byte 0 = bits 3..0, byte 1 = bits 11..4.
    {"4|12@1+", 8, 0xABC, {0xC0, 0xAB, 0, 0, 0, 0, 0, 0}},
    // docs/can-imu-protocol.md: the rolling counter is the high nibble of byte 6.
    {"52|4@1+", 8, 0xC, {0, 0, 0, 0, 0, 0, 0xC0, 0}},
    {"0|64@1+", 8, 0x0102030405060708, {8, 7, 6, 5, 4, 3, 2, 1}},
    // value << 4 = 0xF_1234_5678_9ABC_DEF0, little-endian over nine bytes.
    {"4|64@1+", 12, 0xF123456789ABCDEF, {0xF0, 0xDE, 0xBC, 0x9A, 0x78, 0x56, 0x34, 0x12, 0x0F, 0, 0, 0}},
    // An Intel signal in the last byte of a 64-byte CAN FD frame.
    {"508|4@1+", 64, 0x9,
     [] {
       Bytes b(64, 0);
       b[63] = 0x90;
       return b;
     }()},
};

TEST(DbcLayout, InsertWritesTheHandComputedBytes) {
  for (const LayoutCase& c : kLayoutCases) {
    const Database db = oneSignal(c.layout, c.dlc);
    const Signal& s = db.messages()[0].signal_list[0];
    Bytes frame(c.dlc, 0);
    s.insertRaw(c.raw, frame.data(), frame.size());
    EXPECT_EQ(frame, c.bytes) << c.layout;
  }
}

TEST(DbcLayout, ExtractReadsTheHandComputedBytes) {
  for (const LayoutCase& c : kLayoutCases) {
    const Database db = oneSignal(c.layout, c.dlc);
    const Signal& s = db.messages()[0].signal_list[0];
    EXPECT_EQ(s.extractRaw(c.bytes.data(), c.bytes.size()), c.raw) << c.layout;
    EXPECT_EQ(s.decode(c.bytes.data(), c.bytes.size()), double(c.raw)) << c.layout;
  }
}

TEST(DbcLayout, InsertLeavesEveryOtherBitAsItWas) {
  for (const LayoutCase& c : kLayoutCases) {
    const Database db = oneSignal(c.layout, c.dlc);
    const Signal& s = db.messages()[0].signal_list[0];
    Bytes cleared(c.dlc, 0xFF);
    s.insertRaw(0, cleared.data(), cleared.size());
    unsigned cleared_bits = 0;
    for (std::uint8_t b : cleared) cleared_bits += 8 - unsigned(__builtin_popcount(b));
    EXPECT_EQ(cleared_bits, s.length) << c.layout;
    Bytes frame(c.dlc, 0xFF);
    s.insertRaw(c.raw, frame.data(), frame.size());
    for (std::size_t i = 0; i < c.dlc; ++i) {
      EXPECT_EQ(frame[i], cleared[i] | c.bytes[i]) << c.layout << " byte " << i;
    }
  }
}

TEST(DbcLayout, ShortFramesReadMissingBytesAsZeroAndDecodeToNaN) {
  const Database db = oneSignal("7|16@0+", 8);
  const Signal& s = db.messages()[0].signal_list[0];
  EXPECT_EQ(s.bytesNeeded(), 2u);
  const std::uint8_t one_byte[1] = {0x12};
  EXPECT_EQ(s.extractRaw(one_byte, 1), 0x1200u);
  EXPECT_TRUE(std::isnan(s.decode(one_byte, 1)));
  std::uint8_t out[1] = {0};
  EXPECT_THROW(s.insertRaw(1, out, 1), std::invalid_argument);
}

TEST(DbcLayout, DlcAndLayoutLimitsAreChecked) {
  EXPECT_NO_THROW(oneSignal("0|64@1+", 8));
  EXPECT_NO_THROW(oneSignal("63|8@0+", 8));           // all of byte 7, MSB first
  EXPECT_THROW(oneSignal("56|8@0+", 8), DbcError);    // MSB in bit 0 of byte 7, the rest in byte 8
  EXPECT_THROW(oneSignal("57|8@1+", 8), DbcError);    // bits 57..64: one past byte 7
  EXPECT_THROW(oneSignal("62|8@0+", 8), DbcError);    // byte 7 bits 6..0, then byte 8 bit 7
  EXPECT_THROW(oneSignal("7|65@0+", 16), DbcError);   // longer than 64 bits
  EXPECT_THROW(oneSignal("511|1@1+", 8), DbcError);   // beyond 8 bytes
  EXPECT_NO_THROW(oneSignal("511|1@1+", 64));         // the last bit of CAN FD
  EXPECT_THROW(oneSignal("512|1@1+", 64), DbcError);  // beyond any frame
}

// ---------------------------------------------------------------------------------------------
// Sign, scaling, floats

TEST(DbcValues, SignedIntegersAreTwosComplement) {
  const Database db = oneSignal("0|12@1-", 8);
  const Signal& s = db.messages()[0].signal_list[0];
  EXPECT_EQ(s.rawToPhysical(0x800), -2048.0);
  EXPECT_EQ(s.rawToPhysical(0xFFF), -1.0);
  EXPECT_EQ(s.rawToPhysical(0x7FF), 2047.0);
  EXPECT_EQ(s.encodeRaw(-1.0), 0xFFFu);
  EXPECT_EQ(s.encodeRaw(-2048.0), 0x800u);

  const Database wide = oneSignal("0|64@1-", 8);
  EXPECT_EQ(wide.messages()[0].signal_list[0].rawToPhysical(0x8000000000000000), -9223372036854775808.0);
  const Database one_bit = oneSignal("0|1@1-", 8);
  EXPECT_EQ(one_bit.messages()[0].signal_list[0].rawToPhysical(1), -1.0);
}

TEST(DbcValues, ScalingRoundsHalvesAwayFromZeroAndSaturates) {
  const Database db =
      parseDbc(lines({"BO_ 1 M: 8 A", " SG_ U : 0|8@1+ (0.5,10) [0|0] \"\" B", " SG_ S : 8|8@1- (0.5,0) [0|0] \"\" B"}),
               "t.dbc");
  const Signal& u = db.messages()[0].signal_list[0];
  const Signal& s = db.messages()[0].signal_list[1];
  EXPECT_EQ(u.rawToPhysical(3), 11.5);  // 3 * 0.5 + 10
  EXPECT_EQ(u.encodeRaw(11.26), 3u);    // raw 2.52
  EXPECT_EQ(u.encodeRaw(11.24), 2u);    // raw 2.48
  EXPECT_EQ(u.encodeRaw(10.25), 1u);    // raw 0.5: away from zero
  EXPECT_EQ(u.encodeRaw(0.0), 0u);      // raw -20: the unsigned minimum
  EXPECT_EQ(u.encodeRaw(1e9), 255u);
  EXPECT_EQ(u.encodeRaw(std::nan("")), 0u);
  EXPECT_EQ(s.encodeRaw(-0.25), 0xFFu);  // raw -0.5: away from zero, -1
  EXPECT_EQ(s.encodeRaw(-1e9), 0x80u);   // -128
  EXPECT_EQ(s.encodeRaw(1e9), 0x7Fu);    // +127
  EXPECT_EQ(s.encodeRaw(-std::numeric_limits<double>::infinity()), 0x80u);
  EXPECT_EQ(u.rawMin(), 0.0);
  EXPECT_EQ(u.rawMax(), 255.0);
  EXPECT_EQ(s.rawMin(), -128.0);
  EXPECT_EQ(s.rawMax(), 127.0);
}

TEST(DbcValues, SixtyFourBitIntegersSaturateAtTheirLimits) {
  const Database u = oneSignal("0|64@1+", 8);
  const Database s = oneSignal("0|64@1-", 8);
  EXPECT_EQ(u.messages()[0].signal_list[0].encodeRaw(1e30), ~std::uint64_t{0});
  EXPECT_EQ(u.messages()[0].signal_list[0].encodeRaw(-1.0), 0u);
  EXPECT_EQ(s.messages()[0].signal_list[0].encodeRaw(1e30), 0x7FFFFFFFFFFFFFFFu);
  EXPECT_EQ(s.messages()[0].signal_list[0].encodeRaw(-1e30), 0x8000000000000000u);
  EXPECT_EQ(s.messages()[0].signal_list[0].encodeRaw(-2.0), 0xFFFFFFFFFFFFFFFEu);
}

TEST(DbcValues, FloatSignalsAreIeee754) {
  // IEEE 754: 1.5 is binary32 0x3FC00000 (exponent 127, fraction .1b), binary64
  // 0x3FF8000000000000 (exponent 1023); -2.0 is 0xC0000000 / 0xC000000000000000.
  const Database f32 = oneSignal("0|32@1-", 8, "1");
  const Signal& f = f32.messages()[0].signal_list[0];
  EXPECT_EQ(f.value_type, ValueType::kFloat32);
  const Bytes le_1_5 = {0x00, 0x00, 0xC0, 0x3F, 0, 0, 0, 0};
  EXPECT_EQ(f.decode(le_1_5.data(), 8), 1.5);
  EXPECT_EQ(f.encodeRaw(-2.0), 0xC0000000u);
  EXPECT_EQ(f.encodeRaw(0.1), 0x3DCCCCCDu);    // 0.1 rounded to nearest binary32
  EXPECT_EQ(f.encodeRaw(1e300), 0x7F7FFFFFu);  // the largest finite binary32
  EXPECT_EQ(f.encodeRaw(std::numeric_limits<double>::infinity()), 0x7F800000u);
  EXPECT_TRUE(std::isnan(f.rawToPhysical(f.encodeRaw(std::nan("")))));

  const Database be32 = oneSignal("7|32@0-", 8, "1");
  const Bytes be_1_5 = {0x3F, 0xC0, 0x00, 0x00, 0, 0, 0, 0};
  EXPECT_EQ(be32.messages()[0].signal_list[0].decode(be_1_5.data(), 8), 1.5);

  const Database f64 = oneSignal("0|64@1-", 8, "2");
  const Signal& d = f64.messages()[0].signal_list[0];
  EXPECT_EQ(d.value_type, ValueType::kFloat64);
  const Bytes le64_1_5 = {0, 0, 0, 0, 0, 0, 0xF8, 0x3F};
  EXPECT_EQ(d.decode(le64_1_5.data(), 8), 1.5);
  EXPECT_EQ(d.encodeRaw(-2.0), 0xC000000000000000u);

  // Factor and offset apply to float signals too: 1.5 * 0.5 + 10.
  const Database scaled =
      parseDbc(lines({"BO_ 1 M: 8 A", " SG_ S : 0|32@1- (0.5,10) [0|0] \"\" B", "SIG_VALTYPE_ 1 S : 1;"}), "t.dbc");
  EXPECT_EQ(scaled.messages()[0].signal_list[0].decode(le_1_5.data(), 8), 10.75);
  EXPECT_EQ(scaled.messages()[0].signal_list[0].encodeRaw(10.75), 0x3FC00000u);
}

// ---------------------------------------------------------------------------------------------
// Identifiers and multiplexing

TEST(DbcIds, BitThirtyOneMarksTwentyNineBitIds) {
  // 0x8CF02A80 = 2364549760: the 29-bit id 0x0CF02A80 with DBC's bit 31.
  const Database db = parseDbc(lines({"BO_ 2364549760 ARI: 8 IMU", " SG_ A : 0|8@1+ (1,0) [0|0] \"\" B",
                                      "BO_ 128 STD: 8 IMU", "BO_ 2147483776 EXT: 8 IMU"}),
                               "t.dbc");
  const Message* ari = db.find(0x0CF02A80, true);
  ASSERT_NE(ari, nullptr);
  EXPECT_EQ(ari->name, "ARI");
  EXPECT_TRUE(ari->extended);
  EXPECT_EQ(ari->id, 0x0CF02A80u);
  EXPECT_EQ(db.find(0x0CF02A80, false), nullptr);
  // 0x80 standard and 0x80 extended are two messages.
  EXPECT_EQ(db.find(0x80, false)->name, "STD");
  EXPECT_EQ(db.find(0x80, true)->name, "EXT");
  EXPECT_EQ(db.find(0x81, false), nullptr);
  EXPECT_EQ(db.find(0xFFFFFFFF, false), nullptr);
  EXPECT_EQ(db.findByName("EXT"), db.find(0x80, true));
  EXPECT_EQ(db.findByName("NONE"), nullptr);
}

TEST(DbcMultiplexing, MultiplexedSignalsAreDecodedOnlyForTheirValue) {
  const Database db =
      parseDbc(lines({"BO_ 1792 INFO: 8 A", " SG_ Page M : 0|8@1+ (1,0) [0|0] \"\" B",
                      " SG_ Serial m0 : 8|32@1+ (1,0) [0|0] \"\" B", " SG_ Major m1 : 8|8@1+ (1,0) [0|0] \"\" B",
                      " SG_ Minor m1 : 16|8@1+ (1,0) [0|0] \"\" B", " SG_ Always : 56|8@1+ (1,0) [0|0] \"\" B"}),
               "t.dbc");
  const Message& m = db.messages()[0];
  ASSERT_NE(m.multiplexor(), nullptr);
  EXPECT_EQ(m.multiplexor()->name, "Page");
  EXPECT_EQ(m.findSignal("Major")->mux_role, MuxRole::kMultiplexed);
  EXPECT_EQ(m.findSignal("Major")->mux_value, 1u);
  double physical[5];

  const Bytes page0 = {0x00, 0x78, 0x56, 0x34, 0x12, 0, 0, 0x99};
  EXPECT_EQ(m.decodeAll(page0.data(), 8, physical), 3u);
  EXPECT_EQ(physical[0], 0.0);
  EXPECT_EQ(physical[1], double(0x12345678));
  EXPECT_TRUE(std::isnan(physical[2]));
  EXPECT_TRUE(std::isnan(physical[3]));
  EXPECT_EQ(physical[4], double(0x99));
  EXPECT_TRUE(m.isPresent(*m.findSignal("Serial"), page0.data(), 8));
  EXPECT_FALSE(m.isPresent(*m.findSignal("Major"), page0.data(), 8));

  const Bytes page1 = {0x01, 0x05, 0x07, 0, 0, 0, 0, 0x11};
  EXPECT_EQ(m.decodeAll(page1.data(), 8, physical), 4u);
  EXPECT_TRUE(std::isnan(physical[1]));
  EXPECT_EQ(physical[2], 5.0);
  EXPECT_EQ(physical[3], 7.0);

  const Bytes page2 = {0x02, 0xFF, 0xFF, 0xFF, 0xFF, 0, 0, 0};
  EXPECT_EQ(m.decodeAll(page2.data(), 8, physical), 2u);  // the multiplexor and Always only
  EXPECT_TRUE(std::isnan(physical[1]) && std::isnan(physical[2]) && std::isnan(physical[3]));
}

// ---------------------------------------------------------------------------------------------
// Every signal of every shipped DBC: encode random values, decode them back.

std::uint64_t randomRaw(const Signal& s, std::mt19937_64& rng) {
  if (s.is_signed) {
    const std::int64_t lo =
        s.length == 64 ? std::numeric_limits<std::int64_t>::min() : -(std::int64_t{1} << (s.length - 1));
    const std::int64_t hi =
        s.length == 64 ? std::numeric_limits<std::int64_t>::max() : (std::int64_t{1} << (s.length - 1)) - 1;
    return static_cast<std::uint64_t>(std::uniform_int_distribution<std::int64_t>(lo, hi)(rng));
  }
  const std::uint64_t hi = s.length == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << s.length) - 1;
  return std::uniform_int_distribution<std::uint64_t>(0, hi)(rng);
}

TEST(DbcRoundTrip, EverySignalOfEveryShippedDbc) {
  std::mt19937_64 rng(99);
  std::size_t checked = 0;
  for (const std::string& path : kShippedDbcs) {
    const Database db = loadDbcFile(path);
    ASSERT_FALSE(db.messages().empty()) << path;
    for (const Message& m : db.messages()) {
      std::set<std::uint64_t> mux_values;
      for (const Signal& s : m.signal_list) {
        if (s.mux_role == MuxRole::kMultiplexed) mux_values.insert(s.mux_value);
      }
      for (int trial = 0; trial < 300; ++trial) {
        const std::uint64_t mux_value =
            mux_values.empty() ? 0 : *std::next(mux_values.begin(), trial % mux_values.size());
        Bytes frame(m.dlc);
        for (auto& b : frame) b = static_cast<std::uint8_t>(rng());
        const Bytes before = frame;
        std::vector<std::uint64_t> expected_raw(m.signal_list.size());
        std::vector<double> expected(m.signal_list.size());
        for (std::size_t i = 0; i < m.signal_list.size(); ++i) {
          const Signal& s = m.signal_list[i];
          if (s.mux_role == MuxRole::kMultiplexed && s.mux_value != mux_value) continue;
          double physical;
          if (s.value_type == ValueType::kFloat32) {
            const auto value = static_cast<float>(std::uniform_real_distribution<double>(-1e3, 1e3)(rng));
            std::uint32_t bits;
            std::memcpy(&bits, &value, 4);
            expected_raw[i] = bits;
            physical = double(value) * s.factor + s.offset;
          } else if (s.value_type == ValueType::kFloat64) {
            const double value = std::uniform_real_distribution<double>(-1e9, 1e9)(rng);
            std::memcpy(&expected_raw[i], &value, 8);
            physical = value * s.factor + s.offset;
          } else {
            const std::uint64_t mask = s.length == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << s.length) - 1;
            const std::uint64_t raw = s.mux_role == MuxRole::kMultiplexor ? mux_value : randomRaw(s, rng);
            // randomRaw gives signed values sign-extended to 64 bits; the frame holds `length`.
            const double value = s.is_signed ? double(static_cast<std::int64_t>(raw)) : double(raw);
            expected_raw[i] = raw & mask;
            // Off the raw grid by up to 0.4 LSB: encoding must round back to `raw`.
            const double jitter =
                s.mux_role == MuxRole::kMultiplexor ? 0.0 : std::uniform_real_distribution<double>(-0.4, 0.4)(rng);
            physical = (value + jitter) * s.factor + s.offset;
          }
          expected[i] = physical;
          s.encode(physical, frame.data(), frame.size());
        }
        double decoded[256];
        ASSERT_LE(m.signal_list.size(), 256u);
        m.decodeAll(frame.data(), frame.size(), decoded);
        std::vector<bool> touched(m.dlc * 8, false);
        for (std::size_t i = 0; i < m.signal_list.size(); ++i) {
          const Signal& s = m.signal_list[i];
          const bool present = s.mux_role != MuxRole::kMultiplexed || s.mux_value == mux_value;
          EXPECT_EQ(m.isPresent(s, frame.data(), frame.size()), present) << s.name;
          if (!present) {
            EXPECT_TRUE(std::isnan(decoded[i])) << s.name;
            continue;
          }
          EXPECT_EQ(s.extractRaw(frame.data(), frame.size()), expected_raw[i]) << path << " " << s.name;
          const double tolerance = s.value_type == ValueType::kInteger ? 0.4 * std::abs(s.factor) * (1 + 1e-9)
                                                                       : 1e-15 * std::abs(expected[i]);
          EXPECT_NEAR(decoded[i], expected[i], tolerance) << path << " " << s.name;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 10000u);
}

// ---------------------------------------------------------------------------------------------
// What the reader reads past, and what it refuses (one line each, with the line number)

TEST(DbcSyntax, ReadsPastEverythingElseADbcHolds) {
  const std::string text = lines({
      "VERSION \"x\"",                                               // 1
      "NS_ :",                                                       // 2
      "\tNS_DESC_",                                                  // 3
      "\tCM_",                                                       // 4
      "\tBA_DEF_",                                                   // 5
      "",                                                            // 6
      "BS_: 500 : 12,34",                                            // 7
      "BU_: A B",                                                    // 8
      "VAL_TABLE_ States 1 \"On\" 0 \"Off\" ;",                      // 9
      "BO_ 100 M: 8 A",                                              // 10
      " SG_ S : 0|8@1+ (1,0) [0|0] \"\" B,A",                        // 11
      "",                                                            // 12
      " SG_ T : 8|8@1+ (1,0) [0|0] \"\" Vector__XXX",                // 13
      "BO_TX_BU_ 100 : A,B;",                                        // 14
      "EV_ Env: 0 [0|10] \"\" 0 1 DUMMY_NODE_VECTOR0 Vector__XXX;",  // 15
      "ENVVAR_DATA_ Env: 4;",                                        // 16
      "CM_ \"A network comment",                                     // 17
      "over two lines; with a semicolon\";",                         // 18
      "CM_ BU_ A \"node\";",                                         // 19
      "CM_ BO_ 100 \"message \\\"quoted\\\"\";",                     // 20
      "CM_ SG_ 100 S \"signal",                                      // 21
      "comment\";",                                                  // 22
      "CM_ SG_ 999 X \"a stale comment\";",                          // 23
      "CM_ EV_ Env \"env\";",                                        // 24
      "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;",                // 25
      "BA_DEF_ \"E\" ENUM \"a;\",\"b\";",                            // 26
      "BA_DEF_DEF_ \"GenMsgCycleTime\" 0;",                          // 27
      "BA_ \"GenMsgCycleTime\" BO_ 100 10;",                         // 28
      "BA_DEF_REL_ BU_SG_REL_ \"R\" INT 0 1;",                       // 29
      "VAL_ 100 S 1 \"One\" -1 \"Minus one\" ;",                     // 30
      "VAL_ Env 0 \"zero\";",                                        // 31
      "SIG_GROUP_ 100 G 1 : S T;",                                   // 32
      "SIG_VALTYPE_ 100 T : 0;",                                     // 33
      "// a comment line, as cantools and canmatrix accept",         // 34
      "SG_MUL_VAL_ 100 T S 0-0;",                                    // 35
      "BO_ 3221225472 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX",   // 36
      " SG_ Orphan : 0|8@1+ (1,0) [0|0] \"\" Vector__XXX",           // 37
      "SIG_VALTYPE_ 3221225472 Orphan : 1;",                         // 38
  });
  const Database db = parseDbc(text, "t.dbc");
  ASSERT_EQ(db.messages().size(), 1u);  // the pseudo-message of orphan signals is not a frame
  const Message& m = db.messages()[0];
  EXPECT_EQ(m.comment, "message \"quoted\"");
  EXPECT_EQ(m.signal_list.size(), 2u);
  EXPECT_EQ(m.signal_list[0].comment, "signal\ncomment");
  EXPECT_EQ(m.signal_list[0].receivers, (std::vector<std::string>{"B", "A"}));
  using Values = std::vector<std::pair<std::int64_t, std::string>>;
  EXPECT_EQ(m.signal_list[0].value_descriptions, (Values{{1, "One"}, {-1, "Minus one"}}));
}

TEST(DbcSyntax, CrLfLineEndsAndAByteOrderMarkAreRead) {
  const Database db =
      parseDbc("\xEF\xBB\xBFVERSION \"\"\r\nBO_ 1 M: 8 A\r\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" B\r\n", "t.dbc");
  EXPECT_EQ(db.messages()[0].signal_list[0].receivers, (std::vector<std::string>{"B"}));
}

TEST(DbcErrors, UnknownKeywordAtLineStart) {
  expectRefusedAt(lines({"VERSION \"\"", "", "BO_ 1 M: 8 A", "FOO_ 1 2;"}), 4, "unknown keyword 'FOO_'");
  expectRefusedAt(lines({"VERSION \"\"", "  17 M: 8 A"}), 2, "expected a keyword");
}

TEST(DbcErrors, MalformedSignals) {
  const char* bo = "BO_ 1 M: 8 A";
  expectRefusedAt(lines({bo, " SG_ S : 0|8 1+ (1,0) [0|0] \"\" B"}), 2, "expected '@'");
  expectRefusedAt(lines({bo, " SG_ S : 0|8@2+ (1,0) [0|0] \"\" B"}), 2, "byte order");
  expectRefusedAt(lines({bo, " SG_ S : 0|8@1* (1,0) [0|0] \"\" B"}), 2, "'+' (unsigned) or '-'");
  expectRefusedAt(lines({bo, " SG_ S : 0|8@1+ (1,0)", "[0|0] \"\" B"}), 2, "expected '[' before the minimum");
  expectRefusedAt(lines({bo, " SG_ S : 0|8@1+ (1;0) [0|0] \"\" B"}), 2, "expected ','");
  expectRefusedAt(lines({bo, " SG_ S : 0|8@1+ (1e999,0) [0|0] \"\" B"}), 2, "finite number");
  expectRefusedAt(lines({bo, " SG_ S : 0|8@1+ (0,0) [0|0] \"\" B"}), 2, "factor 0");
  expectRefusedAt(lines({bo, " SG_ S : 0|0@1+ (1,0) [0|0] \"\" B"}), 2, "length 0");
  expectRefusedAt(lines({bo, " SG_ S : 0|99999999999999999999@1+ (1,0) [0|0] \"\" B"}), 2, "out of range");
  expectRefusedAt(lines({bo, " SG_ S X : 0|8@1+ (1,0) [0|0] \"\" B"}), 2, "not a multiplexer indicator");
  expectRefusedAt(lines({bo, " SG_ S m1M : 0|8@1+ (1,0) [0|0] \"\" B"}), 2, "extended multiplexing");
  expectRefusedAt(lines({bo, " SG_ S : 0|8@1+ (1,0) [0|0] \"\" B", " SG_ S : 8|8@1+ (1,0) [0|0] \"\" B"}), 3,
                  "already defined");
  expectRefusedAt(lines({"VERSION \"\"", " SG_ S : 0|8@1+ (1,0) [0|0] \"\" B"}), 2, "SG_ outside a message");
  expectRefusedAt(lines({bo, "CM_ \"x\";", " SG_ S : 0|8@1+ (1,0) [0|0] \"\" B"}), 3, "SG_ outside a message");
}

TEST(DbcErrors, SignalBeyondTheMessagesDlc) {
  expectRefusedAt(lines({"VERSION \"\"", "BO_ 1 M: 2 A", " SG_ A : 0|8@1+ (1,0) [0|0] \"\" B",
                         " SG_ S : 15|2@1+ (1,0) [0|0] \"\" B"}),
                  4, "needs 3 bytes, beyond the 2-byte message M");
  // Motorola from bit 7 of byte 1 down 16 bits: bytes 1 and 2.
  expectRefusedAt(lines({"BO_ 1 M: 2 A", " SG_ S : 15|16@0+ (1,0) [0|0] \"\" B"}), 2, "Motorola) needs 3 bytes");
}

TEST(DbcErrors, OverlappingSignals) {
  expectRefusedAt(lines({"BO_ 1 M: 8 A", " SG_ A : 0|12@1+ (1,0) [0|0] \"\" B", " SG_ B : 16|8@1+ (1,0) [0|0] \"\" B",
                         " SG_ C : 11|2@1+ (1,0) [0|0] \"\" B"}),
                  4, "signal C overlaps signal A (line 2) in message M at bit 11");
  // Motorola 7|12 covers bits 7..0 and 15..12; an Intel nibble at 12..15 collides.
  expectRefusedAt(lines({"BO_ 1 M: 8 A", " SG_ A : 7|12@0+ (1,0) [0|0] \"\" B", " SG_ B : 12|4@1+ (1,0) [0|0] \"\" B"}),
                  3, "overlaps signal A");
  // ... while one at 8..11 does not.
  EXPECT_EQ(
      refusal(lines({"BO_ 1 M: 8 A", " SG_ A : 7|12@0+ (1,0) [0|0] \"\" B", " SG_ B : 8|4@1+ (1,0) [0|0] \"\" B"})),
      "(accepted)");
  // Multiplexed signals of different values may share bits, of the same value may not, and none
  // may share the multiplexor's.
  const char* mux = " SG_ P M : 0|8@1+ (1,0) [0|0] \"\" B";
  EXPECT_EQ(refusal(lines({"BO_ 1 M: 8 A", mux, " SG_ X m0 : 8|16@1+ (1,0) [0|0] \"\" B",
                           " SG_ Y m1 : 8|16@1+ (1,0) [0|0] \"\" B"})),
            "(accepted)");
  expectRefusedAt(
      lines({"BO_ 1 M: 8 A", mux, " SG_ X m1 : 8|16@1+ (1,0) [0|0] \"\" B", " SG_ Y m1 : 16|16@1+ (1,0) [0|0] \"\" B"}),
      4, "signal Y overlaps signal X");
  expectRefusedAt(lines({"BO_ 1 M: 8 A", " SG_ X m1 : 4|8@1+ (1,0) [0|0] \"\" B", mux}), 3, "overlaps");
}

TEST(DbcErrors, MultiplexingWithoutAMultiplexor) {
  expectRefusedAt(lines({"BO_ 1 M: 8 A", " SG_ X m1 : 8|16@1+ (1,0) [0|0] \"\" B"}), 2, "has no multiplexor");
  expectRefusedAt(
      lines({"BO_ 1 M: 8 A", " SG_ P M : 0|2@1+ (1,0) [0|0] \"\" B", " SG_ X m4 : 8|16@1+ (1,0) [0|0] \"\" B"}), 3,
      "cannot hold");
  expectRefusedAt(
      lines({"BO_ 1 M: 8 A", " SG_ P M : 0|2@1+ (1,0) [0|0] \"\" B", " SG_ Q M : 8|2@1+ (1,0) [0|0] \"\" B"}), 3,
      "second multiplexor");
}

TEST(DbcErrors, SigValtypeOfUnknownMessageOrSignalOrWrongLength) {
  const char* bo = "BO_ 1 M: 8 A";
  const char* sg = " SG_ S : 0|16@1- (1,0) [0|0] \"\" B";
  const char* sg32 = " SG_ S : 0|32@1- (1,0) [0|0] \"\" B";
  expectRefusedAt(lines({bo, sg32, "", "SIG_VALTYPE_ 2 S : 1;"}), 4, "message id 2, which no BO_ defines");
  expectRefusedAt(lines({bo, sg32, "SIG_VALTYPE_ 1 T : 1;"}), 3, "signal T, which message M has not");
  expectRefusedAt(lines({bo, sg, "SIG_VALTYPE_ 1 S : 1;"}), 3, "needs 32 bits, not 16");
  expectRefusedAt(lines({bo, sg32, "SIG_VALTYPE_ 1 S : 2;"}), 3, "needs 64 bits, not 32");
  expectRefusedAt(lines({bo, sg32, "SIG_VALTYPE_ 1 S : 3;"}), 3, "0 integer, 1 float, 2 double");
  expectRefusedAt(lines({bo, " SG_ S M : 0|32@1+ (1,0) [0|0] \"\" B", "SIG_VALTYPE_ 1 S : 1;"}), 3,
                  "must be an integer");
}

TEST(DbcErrors, MessageIdsAndLengths) {
  expectRefusedAt(lines({"BO_ 1 M: 8 A", "", "BO_ 1 N: 8 A"}), 3, "message id 0x1 of N is already used by M (line 1)");
  expectRefusedAt(lines({"BO_ 1 M: 8 A", "BO_ 2 M: 8 A"}), 2, "message name M is already used on line 1");
  expectRefusedAt(lines({"BO_ 2048 M: 8 A"}), 1, "exceeds 11 bits and lacks bit 31");
  expectRefusedAt(lines({"BO_ 2684354560 M: 8 A"}), 1, "exceeds 29 bits");  // 0xA0000000
  expectRefusedAt(lines({"BO_ 4294967296 M: 8 A"}), 1, "exceeds 32 bits");
  expectRefusedAt(lines({"BO_ 1 M: 9 A"}), 1, "CAN FD 12, 16");
  expectRefusedAt(lines({"BO_ 1 M: 65 A"}), 1, "length 65");
  expectRefusedAt(lines({"BO_ 1 M 8 A"}), 1, "expected ':' after the message name");
  // The same id as standard and as extended is two messages.
  EXPECT_EQ(refusal(lines({"BO_ 1 M: 8 A", "BO_ 2147483649 N: 8 A"})), "(accepted)");
}

TEST(DbcErrors, UnterminatedStringsAndMissingSemicolons) {
  expectRefusedAt(lines({"BO_ 1 M: 8 A", "CM_ BO_ 1 \"never", "closed;", "BO_ 2 N: 8 A"}), 2, "unterminated string");
  expectRefusedAt(lines({"BO_ 1 M: 8 A", "BA_ \"GenMsgCycleTime\" BO_ 1 10", "BO_ 2 N: 8 A"}), 2,
                  "BA_ has no ';' before the BO_ on line 3");
  expectRefusedAt(lines({"BO_ 1 M: 8 A", "BA_DEF_ \"X\" INT 0 1"}), 2, "no ';' before the end of the file");
  expectRefusedAt(lines({"BO_ 1 M: 8 A", "CM_ BO_ 1 \"x\"", "BO_ 2 N: 8 A"}), 3, "expected ';' at the end of CM_");
  expectRefusedAt(lines({"VERSION"}), 1, "expected version (a quoted string), found the end of the line");
}

TEST(DbcErrors, LineNumbersCountMultiLineCommentsAndCrLf) {
  expectRefusedAt(lines({"CM_ \"one", "two", "three\";", "BO_ 1 M: 8 A", " SG_ S : 0|8@1+ (1,0) [0|0] \"\" B",
                         " SG_ T : 4|8@1+ (1,0) [0|0] \"\" B"}),
                  6, "overlaps");
  expectRefusedAt("VERSION \"\"\r\n\r\nBO_ 1 M: 8 A\r\nWHAT\r\n", 4, "unknown keyword 'WHAT'");
}

TEST(DbcErrors, OversizedTextAndBadFiles) {
  const std::string huge(kMaxDbcBytes + 1, ' ');
  const std::string what = [&] {
    try {
      parseDbc(huge, "big.dbc");
    } catch (const DbcError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  }();
  EXPECT_EQ(what.rfind("big.dbc: size", 0), 0u) << what;
  EXPECT_NE(what.find("16 MiB"), std::string::npos) << what;

  const fs::path dir = fs::temp_directory_path() / ("nf_dbc_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  try {
    loadDbcFile(dir.string());
    ADD_FAILURE() << "a directory was read";
  } catch (const DbcError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir.string() + ": ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  const fs::path file = dir / "broken.dbc";
  std::ofstream(file) << "VERSION \"\"\n\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" B\nSIG_VALTYPE_ 1 S : 1;\n";
  try {
    loadDbcFile(file.string());
    ADD_FAILURE() << "a broken file was read";
  } catch (const DbcError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file.string() + ":5: ", 0), 0u) << e.what();
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// The shipped example profiles, and the fuzz corpus

TEST(DbcExamples, J1939ProfileHasExtendedIdsAndFixedPointRates) {
  const Database db = loadDbcFile(kShippedDbcs[1]);
  const Message* ari = db.find(0x0CF02A80, true);  // priority 3, PGN 0xF02A, source 0x80
  ASSERT_NE(ari, nullptr);
  EXPECT_EQ((ari->id >> 26) & 7, 3u);
  EXPECT_EQ((ari->id >> 8) & 0xFFFF, 0xF02Au);
  EXPECT_EQ(ari->id & 0xFF, 0x80u);
  const Signal* yaw = ari->findSignal("YawRate");
  ASSERT_NE(yaw, nullptr);
  // 1/128 deg/s per bit from -250 deg/s: raw 0x7D00 = 32000 is 0 deg/s, 0xFAFF the top of range.
  const Bytes zero_rate = {0, 0, 0, 0, 0x00, 0x7D, 0, 0};
  EXPECT_EQ(yaw->decode(zero_rate.data(), 8), 0.0);
  EXPECT_EQ(yaw->rawToPhysical(0xFAFF), 64255.0 / 128.0 - 250.0);
  EXPECT_EQ(yaw->rawToPhysical(0xFAFF), yaw->maximum);
  for (const Message& m : db.messages()) EXPECT_TRUE(m.extended) << m.name;
}

TEST(DbcExamples, FloatProfileHasIeeeSignalsAndAMultiplexedInfoPage) {
  const Database db = loadDbcFile(kShippedDbcs[2]);
  for (const char* name : {"IMU_GYRO", "IMU_ACCEL"}) {
    const Message* m = db.findByName(name);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->dlc, 12u);
    for (const Signal& s : m->signal_list) EXPECT_EQ(s.value_type, ValueType::kFloat32) << s.name;
  }
  EXPECT_EQ(db.findByName("IMU_ACCEL")->signal_list[2].byte_order, ByteOrder::kMotorola);
  // Big-endian float32 9.80665 (0x411CE80A) in bytes 8..11 of IMU_ACCEL.
  const Bytes accel = {0, 0, 0, 0, 0, 0, 0, 0, 0x41, 0x1C, 0xE8, 0x0A};
  EXPECT_EQ(db.findByName("IMU_ACCEL")->findSignal("AccelZ")->decode(accel.data(), 12), double(9.80665f));
  EXPECT_EQ(db.findByName("IMU_TIME")->signal_list[0].value_type, ValueType::kFloat64);
  ASSERT_NE(db.findByName("IMU_INFO")->multiplexor(), nullptr);
}

TEST(DbcFuzzCorpus, EveryFileIsReadOrRefusedWithOneLineNamingIt) {
  std::size_t files = 0, refused = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(NF_DBC_CORPUS_DIR)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ++files;
    try {
      const Database db = parseDbc(text, "corpus.dbc");
      // What a reader does next with an accepted file: decode a frame with every message.
      const std::uint8_t frame[kMaxPayloadBytes] = {0x5A, 0xA5, 0xFF, 0x00, 0x12, 0x34, 0x56, 0x78};
      std::vector<double> physical;
      for (const Message& m : db.messages()) {
        physical.resize(m.signal_list.size());
        m.decodeAll(frame, m.dlc, physical.data());
      }
    } catch (const DbcError& e) {
      ++refused;
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("corpus.dbc:", 0), 0u) << entry.path() << ": " << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << entry.path() << ": " << what;
    }
  }
  EXPECT_GE(files, 5u);
  EXPECT_GT(refused, 0u);
  EXPECT_LT(refused, files);
}

}  // namespace
}  // namespace nf::hal::can::dbc
