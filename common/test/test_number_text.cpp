#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "dmu/common/number_text.hpp"

namespace {

using dmu::common::append_shortest;
using dmu::common::fixed;
using dmu::common::shortest;

double read_back(const std::string& s) {
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_EQ(r.ec, std::errc()) << s;
  EXPECT_EQ(r.ptr, s.data() + s.size()) << s;
  return v;
}

TEST(NumberText, ShortestWritesTheFiguresTheFilesHaveAlwaysHad) {
  EXPECT_EQ(shortest(0.0), "0");
  EXPECT_EQ(shortest(-0.0), "-0");
  EXPECT_EQ(shortest(1.0), "1");
  EXPECT_EQ(shortest(0.1), "0.1");
  EXPECT_EQ(shortest(-2.5), "-2.5");
  EXPECT_EQ(shortest(1e-7), "1e-07");
  EXPECT_EQ(shortest(123456789012.0), "123456789012");
  EXPECT_EQ(shortest(1e22), "1e+22");
  EXPECT_EQ(shortest(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(shortest(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(shortest(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(shortest(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(shortest(-std::numeric_limits<double>::denorm_min()), "-5e-324");
  EXPECT_EQ(shortest(std::numeric_limits<double>::lowest()), "-1.7976931348623157e+308");
}

// Any finite double, by its bits (seeded): the text reads back to the same bits, and no
// text of fewer significant digits (%.Ng) does.
TEST(NumberText, ShortestReadsBackExactlyAndIsShortest) {
  std::mt19937_64 rng(15);
  for (int i = 0; i < 20000; ++i) {
    const double v = std::bit_cast<double>(rng());
    if (!std::isfinite(v)) continue;
    const std::string s = shortest(v);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(read_back(s)), std::bit_cast<std::uint64_t>(v)) << s;
    // Significant digits: the mantissa's, without leading zeros ("0.001") or an integer's
    // trailing ones ("100").
    std::string figures;
    for (char c : s.substr(0, s.find('e')))
      if (c >= '0' && c <= '9') figures += c;
    figures.erase(0, figures.find_first_not_of('0'));
    figures.erase(figures.find_last_not_of('0') + 1);
    const std::size_t digits = figures.size();
    // An integer written without an exponent has all its digits (to_chars writes the value in
    // full where that is the shorter form): shortness is about the others.
    const bool integer = s.find_first_of(".e") == std::string::npos;
    if (digits > 1 && !integer) {
      char buf[320];  // %g of at most 16 significant digits
      std::snprintf(buf, sizeof buf, "%.*g", static_cast<int>(digits) - 1, v);
      EXPECT_NE(read_back(buf), v) << s << " is not the shortest: " << buf;
    }
  }
}

TEST(NumberText, AppendShortestAppendsWhatShortestReturns) {
  std::string row = "7";
  for (double v : {0.25, -1e-300, 3.0}) {
    row += ',';
    append_shortest(row, v);
  }
  EXPECT_EQ(row, "7,0.25,-1e-300,3");
}

TEST(NumberText, FixedIsPrintfs) {
  EXPECT_EQ(fixed(1.25, 1), "1.2");  // to nearest, ties to even on the binary value
  EXPECT_EQ(fixed(2.0 / 3.0, 4), "0.6667");
  EXPECT_EQ(fixed(-0.04, 1), "-0.0");
  EXPECT_EQ(fixed(12.5, 0), "12");
  EXPECT_EQ(fixed(std::numeric_limits<double>::quiet_NaN(), 2), "nan");
  EXPECT_EQ(fixed(-std::numeric_limits<double>::infinity(), 2), "-inf");
  const std::string big = fixed(std::numeric_limits<double>::max(), 400);
  EXPECT_EQ(big.size(), 309u + 1 + 400) << "more than the buffer holds, in full";
  EXPECT_EQ(big.substr(0, 6), "179769");
}

}  // namespace
