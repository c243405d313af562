#include <gtest/gtest.h>

#include <functional>
#include <limits>

#include "dmu/common/yaml_fields.hpp"

namespace {

using dmu::common::YamlError;
using dmu::common::YamlFields;

const YamlFields kFile("f.yaml");

// The message of the refusal, or "" when the reader accepted.
std::string refusal(const std::function<void()>& read) {
  try {
    read();
  } catch (const YamlError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_REFUSED(read, expected)                                       \
  do {                                                                       \
    const std::string message_ = refusal([&] { (void)(read); });             \
    EXPECT_NE(message_.find(expected), std::string::npos)                    \
        << "expected '" << (expected) << "'\n     got '" << message_ << "'"; \
  } while (0)

TEST(YamlFields, ASyntaxErrorNamesTheFileLineAndColumn) {
  EXPECT_REFUSED(kFile.load("a: [1\nb: 2\n"), "f.yaml:2:");
  EXPECT_REFUSED(kFile.load("a: [1\nb: 2\n"), "YAML syntax error");
  EXPECT_EQ(kFile.load("a: 1\n")["a"].Scalar(), "1");
}

TEST(YamlFields, OnlyAllowedKeysAndNoneTwice) {
  const auto doc = kFile.load("a: 1\nb: 2\n");
  EXPECT_NO_THROW(kFile.only_keys(doc, {"a", "b", "c"}, "the thing"));
  EXPECT_REFUSED(kFile.only_keys(doc, {"a"}, "the thing"),
                 "f.yaml:2:1: unknown key 'b' in the thing (allowed: a)");
  EXPECT_REFUSED(kFile.only_keys(kFile.load("a: 1\nb: 2\na: 3\n"), {"a", "b"}, "the thing"),
                 "f.yaml:3:1: 'a' is given twice in the thing (first at line 1); keep one");
  EXPECT_REFUSED(kFile.only_keys(kFile.load("[a, b]"), {"a"}, "the thing"),
                 "f.yaml:1:1: the thing must be a mapping");
  EXPECT_REFUSED(kFile.only_keys(kFile.load("? [a]\n: 1\n"), {"a"}, "the thing"),
                 "a key in the thing must be a plain name");
}

TEST(YamlFields, UniqueKeysLooksIntoEveryMappingWithin) {
  EXPECT_NO_THROW(
      kFile.unique_keys(kFile.load("a: {x: 1}\nb: {x: 2}\nc: [{x: 1}, {x: 2}]\n"), "params"));
  EXPECT_REFUSED(kFile.unique_keys(kFile.load("a: {x: 1, y: 2, x: 3}\n"), "params"),
                 "f.yaml:1:17: 'x' is given twice in params (first at line 1)");
  EXPECT_REFUSED(kFile.unique_keys(kFile.load("a:\n  - {k: 1}\n  - k: 1\n    k: 2\n"), "params"),
                 "f.yaml:4:5: 'k' is given twice in params (first at line 3)");
}

TEST(YamlFields, RequireNamesWhatIsMissingAndTheHint) {
  const auto doc = kFile.load("a: 1\nb: ~\n");
  EXPECT_EQ(kFile.require(doc, "a", "the thing").Scalar(), "1");
  EXPECT_REFUSED(kFile.require(doc, "b", "the thing"), "f.yaml:1:1: the thing needs 'b'");
  EXPECT_REFUSED(kFile.require(doc, "c", "the thing", "a number of seconds"),
                 "the thing needs 'c': a number of seconds");
}

TEST(YamlFields, NumbersAreFiniteBeforeAnyRangeCheck) {
  const auto doc = kFile.load(
      "n: -2.5\nnan: .nan\ninf: -.inf\nword: fast\nlist: [1]\nzero: 0\nthree: [1, 2, 3]\n");
  EXPECT_EQ(kFile.number(doc["n"], "n"), -2.5);
  EXPECT_REFUSED(kFile.number(doc["nan"], "speed"),
                 "f.yaml:2:6: speed must be a finite number, not '.nan'");
  EXPECT_REFUSED(kFile.number(doc["inf"], "speed"), "speed must be a finite number, not '-.inf'");
  // NaN would pass "> 0": the finite check comes first.
  EXPECT_REFUSED(kFile.positive(doc["nan"], "speed"), "speed must be a finite number");
  EXPECT_REFUSED(kFile.number(doc["word"], "speed"), "speed must be a number, not 'fast'");
  EXPECT_REFUSED(kFile.number(doc["list"], "speed"), "f.yaml:5:7: speed must be a number");
  EXPECT_REFUSED(kFile.positive(doc["zero"], "speed"), "speed must be > 0");
  EXPECT_REFUSED(kFile.positive(doc["n"], "speed"), "speed must be > 0");
  EXPECT_EQ(kFile.numbers(doc["three"], 3, "xyz"), (std::vector<double>{1, 2, 3}));
  EXPECT_REFUSED(kFile.numbers(doc["three"], 2, "xy"), "xy must be a list of 2 numbers");
  EXPECT_REFUSED(kFile.numbers(doc["n"], 1, "x"), "x must be a list of 1 numbers");
}

TEST(YamlFields, WholeNumbersAndCounts) {
  const auto doc = kFile.load("a: 3\nb: 2.5\nc: 0\nd: 1e16\ne: 233\n");
  EXPECT_EQ(kFile.count(doc["a"], "rate", 1), 3u);
  EXPECT_REFUSED(kFile.count(doc["b"], "rate", 1), "f.yaml:2:4: rate must be a whole number >= 1");
  EXPECT_REFUSED(kFile.count(doc["c"], "rate", 1), "rate must be a whole number >= 1");
  EXPECT_REFUSED(kFile.count(doc["d"], "rate", 1), "rate must be a whole number >= 1");
  EXPECT_EQ(kFile.whole(doc["a"], "domain", 0, 232), 3);
  EXPECT_REFUSED(kFile.whole(doc["e"], "domain", 0, 232),
                 "domain must be a whole number from 0 to 232, not '233'");
  EXPECT_REFUSED(kFile.whole(doc["b"], "domain", 0, 232), "not '2.5'");
}

TEST(YamlFields, FlagsTextsAndIdentifiers) {
  const auto doc = kFile.load(
      "yes: true\nno: false\nmaybe: perhaps\nempty: ''\nlist: [a]\nname: arm-1.tool_2\n"
      "spaced: a b\nlong: abcdefghij\n");
  EXPECT_TRUE(kFile.flag(doc["yes"], "paused"));
  EXPECT_FALSE(kFile.flag(doc["no"], "paused"));
  EXPECT_REFUSED(kFile.flag(doc["maybe"], "paused"), "f.yaml:3:8: paused must be true or false");
  EXPECT_REFUSED(kFile.text(doc["empty"], "mode"), "f.yaml:4:8: mode must not be empty");
  EXPECT_REFUSED(kFile.text(doc["list"], "mode"), "mode must be a string");
  EXPECT_EQ(kFile.text(doc["long"], "mode"), "abcdefghij");
  EXPECT_REFUSED(kFile.text(doc["long"], "mode", 9), "mode is longer than 9 characters");
  EXPECT_EQ(kFile.text(doc["long"], "mode", 10), "abcdefghij");
  EXPECT_EQ(kFile.identifier(doc["name"], "id"), "arm-1.tool_2");
  EXPECT_REFUSED(kFile.identifier(doc["spaced"], "id"),
                 "f.yaml:7:9: id 'a b' may hold only letters, digits, '_', '-' and '.'");
  EXPECT_REFUSED(kFile.identifier(doc["long"], "id", 4), "id is longer than 4 characters");
}

TEST(YamlFields, OneOfAFewWordsNamesThemAll) {
  const auto doc = kFile.load("a: rad\nb: grad\nc: [deg]\n");
  EXPECT_EQ(kFile.one_of(doc["a"], "unit", {"deg", "rad"}), 1u);
  EXPECT_REFUSED(kFile.one_of(doc["b"], "unit", {"deg", "rad"}),
                 "f.yaml:2:4: unit must be 'deg' or 'rad', not 'grad'");
  EXPECT_REFUSED(kFile.one_of(doc["b"], "unit", {"deg", "rad", "turn"}),
                 "unit must be 'deg', 'rad' or 'turn', not 'grad'");
  EXPECT_REFUSED(kFile.one_of(doc["c"], "unit", {"deg", "rad"}), "unit must be a string");
}

TEST(YamlFields, ANodeNotInTheFileIsPlacedAtTheFileAlone) {
  const auto doc = kFile.load("a: 1\n");
  EXPECT_EQ(kFile.where(doc["a"]), "f.yaml:1:4");
  EXPECT_EQ(kFile.where(doc["missing"]), "f.yaml");
  EXPECT_REFUSED(kFile.require(doc, "b", "the thing"), "f.yaml:1:1: the thing needs 'b'");
}

}  // namespace
