#include "dmu/common/json_text.hpp"

#include <cmath>

namespace dmu::common {

Json json_number(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

Json json_number(std::optional<double> v) {
  return v ? json_number(*v) : Json(nullptr);
}

std::string json_text(const Json& document) {
  return document.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

std::string json_line(const Json& value) {
  return value.dump(-1, ' ', false, Json::error_handler_t::replace);
}

}  // namespace dmu::common
