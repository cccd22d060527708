#include "nf/input/json_input.h"

#include <gtest/gtest.h>

#include <string>

namespace {

using nf::input::InputError;
using nf::input::parseJson;
using nlohmann::json;

std::string errorOf(const std::string& text) {
  try {
    parseJson(text, "f.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

std::string nested(int depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}

TEST(JsonInput, ParsesWhatTheDomParserParses) {
  const std::string text = R"({"a": [1, 2.5, -3, "x", true, null, {"b": {}}], "c": 18446744073709551615})";
  EXPECT_EQ(parseJson(text, "f.json"), json::parse(text));
  EXPECT_EQ(parseJson("\xEF\xBB\xBF{\"a\": 1}", "f.json"), json::parse("{\"a\": 1}"));  // UTF-8 BOM
}

TEST(JsonInput, RefusesNestingBeyondTheLimitBeforeGoingDeeper) {
  EXPECT_EQ(parseJson(nested(nf::input::kMaxJsonDepth), "f.json"), json::parse(nested(nf::input::kMaxJsonDepth)));
  EXPECT_EQ(errorOf(nested(nf::input::kMaxJsonDepth + 1)),
            "f.json:1: nesting deeper than 32 levels (at [0][0][0][0][0][0][0][0][0][0][0][0][0][...)");
  // 100,000 levels crashed the readers; refused as quickly as 33.
  EXPECT_EQ(errorOf("{\"gyro\":\n" + nested(100000) + "}").substr(0, 57),
            "f.json:2: nesting deeper than 32 levels (at gyro[0][0][0]");
  std::string objects;
  for (int i = 0; i < 100000; ++i) objects += "{\"k\":";
  EXPECT_EQ(errorOf(objects).substr(0, 39), "f.json:1: nesting deeper than 32 levels");
}

TEST(JsonInput, RefusesDuplicateKeysNamingPathAndLines) {
  EXPECT_EQ(errorOf("{\"repeats\": 1,\n \"repeats\": 3}"),
            "f.json:2: duplicate key 'repeats' (first at line 1; the second would silently replace the first)");
  EXPECT_EQ(errorOf("{\"a\": [{\"x\": 1}, {\"x\": 1,\n\n \"x\": 2}]}").substr(0, 38),
            "f.json:3: duplicate key 'a[1].x' (firs");
  EXPECT_EQ(parseJson("{\"a\": {\"x\": 1}, \"b\": {\"x\": 1}, \"x\": [{\"x\": 0}, {\"x\": 1}]}", "f.json")["b"]["x"],
            1);
}

TEST(JsonInput, RefusesNumbersBeyondDoubleNamingTheField) {
  EXPECT_EQ(errorOf("{\"gyro\": {\n  \"arw\": 1e400}}"),
            "f.json:2: gyro.arw: number 1e400 is beyond the range of a double");
  EXPECT_EQ(errorOf("[1, -1e999]"), "f.json:1: [1]: number -1e999 is beyond the range of a double");
  EXPECT_EQ(errorOf("1e400"), "f.json:1: number 1e400 is beyond the range of a double");
  EXPECT_EQ(parseJson("[1e308, 1e-400]", "f.json")[0], 1e308);  // underflow to 0 is a number
}

TEST(JsonInput, InvalidJsonNamesLineColumnAndField) {
  EXPECT_EQ(errorOf("{\n  \"a\": [1,,2]\n}"), "f.json:2:11: invalid JSON (in a[1])");
  EXPECT_EQ(errorOf("{\"a\": 1} x"), "f.json:1:10: invalid JSON");
  EXPECT_EQ(errorOf(""), "f.json: empty, not JSON");
  EXPECT_EQ(errorOf(" \n\t"), "f.json: empty, not JSON");
  EXPECT_EQ(errorOf("\"\xFF\""), "f.json:1:2: invalid JSON");
}

TEST(JsonInput, ExcerptsAreShortAndOneLine) {
  EXPECT_EQ(nf::input::jsonExcerpt(json::array({1, 2, 3})), "[1,2,3]");
  const std::string long_value = nf::input::jsonExcerpt(json(std::string(1000, 'x')));
  EXPECT_EQ(long_value.size(), 43u);
  EXPECT_EQ(nf::input::jsonExcerpt(json("a\nb")), "\"a\\nb\"");
  // A key of a million characters in a duplicate-key message is cut too.
  const std::string key(1000000, 'k');
  EXPECT_LT(errorOf("{\"" + key + "\": 1, \"" + key + "\": 2}").size(), 200u);
}

}  // namespace
