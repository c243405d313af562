#include "dmu/common/number_text.hpp"

#include <charconv>
#include <cstdio>
#include <stdexcept>

namespace dmu::common {

void append_shortest(std::string& out, double v) {
  // 24 characters hold any double's shortest form ("-2.2250738585072014e-308" is 24).
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
  out.append(buf, end);
}

std::string shortest(double v) {
  std::string out;
  append_shortest(out, v);
  return out;
}

std::string fixed(double v, int decimals) {
  // Room for DBL_MAX in full (309 digits) and the decimals asked for.
  char buf[352];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  if (n < 0)
    throw std::invalid_argument("fixed: no text for " + std::to_string(decimals) + " decimals");
  const auto size = static_cast<std::size_t>(n);
  if (size < sizeof buf) return std::string(buf, size);
  std::string out(size + 1, '\0');  // more decimals than the buffer holds
  std::snprintf(out.data(), out.size(), "%.*f", decimals, v);
  out.resize(size);
  return out;
}

}  // namespace dmu::common
