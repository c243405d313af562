#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "dmu/common/json_text.hpp"

namespace {

using dmu::common::Json;
using dmu::common::json_line;
using dmu::common::json_number;
using dmu::common::json_text;

TEST(JsonText, NoNumberThatJsonCannotHoldIsWritten) {
  EXPECT_EQ(json_number(std::numeric_limits<double>::quiet_NaN()), nullptr);
  EXPECT_EQ(json_number(std::numeric_limits<double>::infinity()), nullptr);
  EXPECT_EQ(json_number(-std::numeric_limits<double>::infinity()), nullptr);
  EXPECT_EQ(json_number(std::nullopt), nullptr);
  EXPECT_EQ(json_number(std::optional<double>(2.5)), 2.5);
  EXPECT_EQ(json_line({{"a", json_number(std::nan(""))}}), R"({"a":null})");
}

TEST(JsonText, KeysStayInTheOrderWrittenAndTheFileEndsWithANewline) {
  Json j;
  j["zeta"] = 1;
  j["alpha"] = {{"y", true}, {"b", "text"}};
  j["mid"] = Json::array({1, 2});
  EXPECT_EQ(json_text(j),
            "{\n  \"zeta\": 1,\n  \"alpha\": {\n    \"y\": true,\n    \"b\": \"text\"\n  },\n"
            "  \"mid\": [\n    1,\n    2\n  ]\n}\n");
  EXPECT_EQ(json_line(j), R"({"zeta":1,"alpha":{"y":true,"b":"text"},"mid":[1,2]})");
}

// The exact figures of a report read back to the same doubles (seeded, across magnitudes).
TEST(JsonText, NumbersReadBackToTheSameDouble) {
  std::mt19937_64 random(15);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int k = 0; k < 2000; ++k) {
    const double v = std::ldexp(mantissa(random), exponent(random));
    const Json back = Json::parse(json_line(Json::array({json_number(v)})));
    EXPECT_EQ(back[0].get<double>(), v) << json_line(Json::array({v}));
  }
  for (double v : {0.0, -0.0, 1.0, 1e-6, 0.1, 1e21, 5e-324, 1.7976931348623157e308}) {
    const Json back = Json::parse(json_line(Json::array({v})));
    EXPECT_EQ(back[0].get<double>(), v) << json_line(Json::array({v}));
  }
}

TEST(JsonText, TextIsEscapedAndABrokenUtf8ByteStillGivesJson) {
  EXPECT_EQ(json_line("a \"b\" \\ \n\x01 é"), R"("a \"b\" \\ \n\u0001 é")");
  const std::string broken = json_line(std::string("bad \xff byte"));
  EXPECT_EQ(Json::parse(broken), "bad \xEF\xBF\xBD byte");  // U+FFFD
}

}  // namespace
