#pragma once
// JSON through one well-kept library (nlohmann/json): report.json, verification.json, the
// journal's lists of names. Documents keep their keys in the order written, so that a file reads
// as its structure.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace dmu::common {

using Json = nlohmann::ordered_json;

// A finite number, or null: JSON has no NaN and no infinity, and a missing figure is no figure.
Json json_number(double v);
Json json_number(std::optional<double> v);

// The document as the project's files hold it: two-space indentation, a newline at the end,
// UTF-8 as it is (a byte that is no UTF-8 becomes U+FFFD rather than an invalid file). Numbers
// are the shortest text that reads back to the same double (nlohmann writes 1e-06, and 1.0 for
// a whole double).
std::string json_text(const Json& document);
// The same on one line, without spaces: a value in a database column or a message.
std::string json_line(const Json& value);

}  // namespace dmu::common
