#pragma once
// Fields of a YAML file read and checked one by one, every refusal naming file:line:column, the
// field and what to write instead: the scenario parser and dmu-launch's session files read
// their files through it, so that both say the same about the same mistake.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace dmu::common {

// What every reader below throws; a parser turns it into its own error type at its boundary.
class YamlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class YamlFields {
 public:
  explicit YamlFields(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }

  // "FILE:LINE:COLUMN", or "FILE" for a node that is not in the file (a missing key).
  std::string where(const YAML::Node& node) const;
  [[noreturn]] void fail(const YAML::Node& node, const std::string& what) const;

  // The document, or "FILE:LINE:COLUMN: YAML syntax error: ...".
  YAML::Node load(const std::string& yaml_text) const;

  // A mapping with only allowed keys, none of them twice: yaml-cpp keeps both entries of a key
  // written twice and finds only the first, so the second would be ignored without a word.
  void only_keys(const YAML::Node& map, const std::set<std::string>& allowed,
                 const std::string& what) const;
  // No key twice in this mapping nor in any mapping or list within it (free-form mappings:
  // DOF names to values, an agent's params).
  void unique_keys(const YAML::Node& node, const std::string& what) const;

  // map[key], or "WHAT needs 'KEY'[: HINT]" (null counts as missing).
  YAML::Node require(const YAML::Node& map, const std::string& key, const std::string& what,
                     const std::string& hint = "") const;

  // Non-finite values are refused before any range check: NaN passes every comparison.
  double number(const YAML::Node& n, const std::string& what) const;
  double positive(const YAML::Node& n, const std::string& what) const;
  // A list of exactly `count` numbers.
  std::vector<double> numbers(const YAML::Node& n, std::size_t count,
                              const std::string& what) const;
  // A whole number >= min (and below 1e15, where doubles stop counting by one).
  std::uint64_t count(const YAML::Node& n, const std::string& what, std::uint64_t min) const;
  // A whole number within [min, max].
  long long whole(const YAML::Node& n, const std::string& what, double min, double max) const;
  bool flag(const YAML::Node& n, const std::string& what) const;

  // A non-empty string of at most max_length characters (0: any length).
  std::string text(const YAML::Node& n, const std::string& what, std::size_t max_length = 0) const;
  // One of a few words, as its index in `options`: "WHAT must be 'a' or 'b', not 'c'".
  std::size_t one_of(const YAML::Node& n, const std::string& what,
                     const std::vector<std::string>& options) const;
  // Names end up in file names, CSV headers, log lines and status tables: a text of letters,
  // digits, '_', '-' and '.' only.
  std::string identifier(const YAML::Node& n, const std::string& what,
                         std::size_t max_length = 0) const;

 private:
  void no_key_twice(const YAML::Node& map, const std::string& what) const;

  std::string source_;
};

}  // namespace dmu::common
