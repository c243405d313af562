#include "dmu/common/yaml_fields.hpp"

#include <cctype>
#include <cmath>
#include <map>
#include <sstream>

namespace dmu::common {

std::string YamlFields::where(const YAML::Node& node) const {
  std::ostringstream os;
  os << source_;
  if (node.IsDefined() && node.Mark().line >= 0)
    os << ":" << node.Mark().line + 1 << ":" << node.Mark().column + 1;
  return os.str();
}

void YamlFields::fail(const YAML::Node& node, const std::string& what) const {
  throw YamlError(where(node) + ": " + what);
}

YAML::Node YamlFields::load(const std::string& yaml_text) const {
  try {
    return YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw YamlError(source_ + ":" + std::to_string(e.mark.line + 1) + ":" +
                    std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
}

void YamlFields::no_key_twice(const YAML::Node& map, const std::string& what) const {
  std::map<std::string, int> first_line;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) fail(kv.first, "a key in " + what + " must be a plain name");
    const auto [it, fresh] = first_line.emplace(kv.first.Scalar(), kv.first.Mark().line + 1);
    if (!fresh)
      fail(kv.first, "'" + it->first + "' is given twice in " + what + " (first at line " +
                         std::to_string(it->second) + "); keep one");
  }
}

void YamlFields::only_keys(const YAML::Node& map, const std::set<std::string>& allowed,
                           const std::string& what) const {
  if (!map.IsMap()) fail(map, what + " must be a mapping");
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) fail(kv.first, "a key in " + what + " must be a plain name");
    const auto& key = kv.first.Scalar();
    if (!allowed.contains(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(kv.first, "unknown key '" + key + "' in " + what + " (allowed: " + list + ")");
    }
  }
  no_key_twice(map, what);
}

void YamlFields::unique_keys(const YAML::Node& node, const std::string& what) const {
  if (node.IsMap()) {
    no_key_twice(node, what);
    for (const auto& kv : node) unique_keys(kv.second, what);
  } else if (node.IsSequence()) {
    for (const auto& item : node) unique_keys(item, what);
  }
}

YAML::Node YamlFields::require(const YAML::Node& map, const std::string& key,
                               const std::string& what, const std::string& hint) const {
  const YAML::Node n = map[key];
  if (!n.IsDefined() || n.IsNull())
    fail(map, what + " needs '" + key + "'" + (hint.empty() ? "" : ": " + hint));
  return n;
}

double YamlFields::number(const YAML::Node& n, const std::string& what) const {
  if (!n.IsScalar()) fail(n, what + " must be a number");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(n, what + " must be a number, not '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail(n, what + " must be a finite number, not '" + n.Scalar() + "'");
  return v;
}

double YamlFields::positive(const YAML::Node& n, const std::string& what) const {
  const double v = number(n, what);
  if (v <= 0.0) fail(n, what + " must be > 0");
  return v;
}

std::vector<double> YamlFields::numbers(const YAML::Node& n, std::size_t count,
                                        const std::string& what) const {
  if (!n.IsSequence() || n.size() != count)
    fail(n, what + " must be a list of " + std::to_string(count) + " numbers");
  std::vector<double> v;
  for (const auto& x : n) v.push_back(number(x, what));
  return v;
}

std::uint64_t YamlFields::count(const YAML::Node& n, const std::string& what,
                                std::uint64_t min) const {
  const double v = number(n, what);
  if (v < static_cast<double>(min) || v != std::floor(v) || v > 1e15)
    fail(n, what + " must be a whole number >= " + std::to_string(min));
  return static_cast<std::uint64_t>(v);
}

long long YamlFields::whole(const YAML::Node& n, const std::string& what, double min,
                            double max) const {
  const double v = number(n, what);
  if (v != std::floor(v) || v < min || v > max) {
    std::ostringstream os;
    os << what << " must be a whole number from " << min << " to " << max << ", not '" << n.Scalar()
       << "'";
    fail(n, os.str());
  }
  return static_cast<long long>(v);
}

bool YamlFields::flag(const YAML::Node& n, const std::string& what) const {
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(n, what + " must be true or false");
  }
}

std::string YamlFields::text(const YAML::Node& n, const std::string& what,
                             std::size_t max_length) const {
  if (!n.IsScalar()) fail(n, what + " must be a string");
  const auto& s = n.Scalar();
  if (s.empty()) fail(n, what + " must not be empty");
  if (max_length > 0 && s.size() > max_length)
    fail(n, what + " is longer than " + std::to_string(max_length) + " characters");
  return s;
}

std::size_t YamlFields::one_of(const YAML::Node& n, const std::string& what,
                               const std::vector<std::string>& options) const {
  const std::string s = text(n, what);
  std::string list;
  for (std::size_t k = 0; k < options.size(); ++k) {
    if (options[k] == s) return k;
    list += (k == 0 ? "'" : k + 1 == options.size() ? " or '" : ", '") + options[k] + "'";
  }
  fail(n, what + " must be " + list + ", not '" + s + "'");
}

std::string YamlFields::identifier(const YAML::Node& n, const std::string& what,
                                   std::size_t max_length) const {
  auto s = text(n, what, max_length);
  for (char ch : s)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
      fail(n, what + " '" + s + "' may hold only letters, digits, '_', '-' and '.'");
  return s;
}

}  // namespace dmu::common
