// Golden.<scenario>: every shipped lockstep scenario run with the built executables (one
// process per agent, the blackboard, dmu-operator replaying the tests' recordings), its
// trajectory.csv (and view.csv) compared byte for byte with the reference in tests/golden/.
// The references were produced before a refactor; a refactor must not change one byte.
// DMU_GOLDEN_REGENERATE=1 writes the references instead (tests/golden/regenerate.sh; the README
// says when that is legitimate).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "process_test.hpp"

namespace dmu::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// One line of cases.txt.
struct Case {
  std::string name;
  int exit_code = 0;
  std::string scenario;                       // a path from the repository root, or builtin:NAME
  std::vector<std::string> options;           // for dmu-blackboard
  std::map<std::string, std::string> replay;  // operator id -> recording (from the root)
  std::string reference;                      // whose references to compare with
  int line = 0;
};

const fs::path kRoot = DMU_SOURCE_DIR;
const fs::path kGolden = kRoot / "tests" / "golden";

std::vector<Case> read_cases(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::vector<Case> cases;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (const auto hash = text.find('#'); hash != std::string::npos) text.resize(hash);
    std::istringstream words(text);
    Case c;
    c.line = line;
    if (!(words >> c.name)) continue;
    const std::string where = file.string() + ":" + std::to_string(line) + ": ";
    if (!(words >> c.exit_code >> c.scenario))
      throw std::runtime_error(where + "expected NAME EXIT SCENARIO [OPTION...]");
    c.reference = c.name;
    for (std::string w; words >> w;) {
      if (w.starts_with("replay:")) {
        const auto eq = w.find('=');
        if (eq == std::string::npos)
          throw std::runtime_error(where + "replay:ID=FILE, not '" + w + "'");
        c.replay[w.substr(7, eq - 7)] = w.substr(eq + 1);
      } else if (w.starts_with("reference:")) {
        c.reference = w.substr(10);
      } else {
        c.options.push_back(w);
      }
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string::size_type from = 0;
  for (auto at = s.find(sep); at != std::string::npos; at = s.find(sep, from)) {
    out.push_back(s.substr(from, at - from));
    from = at + 1;
  }
  out.push_back(s.substr(from));
  return out;
}

// Where `actual` first departs from `expected`: the row (its line and its first field, the
// tick), the column by its header name, both values. Empty when they are the same.
std::string first_difference(const std::string& expected, const std::string& actual) {
  if (expected == actual) return {};
  // Lines without the empty one after the last newline, so that a missing row is a missing row.
  const auto lines = [](const std::string& text) {
    auto l = split(text, '\n');
    if (l.size() > 1 && l.back().empty()) l.pop_back();
    return l;
  };
  const auto want = lines(expected);
  const auto got = lines(actual);
  const auto header = split(want.empty() ? std::string() : want.front(), ',');
  std::ostringstream os;
  for (std::size_t r = 0; r < std::max(want.size(), got.size()); ++r) {
    if (r >= want.size() || r >= got.size()) {
      os << "the reference has " << want.size() << " lines, the run " << got.size()
         << "; from line " << r + 1 << " on only "
         << (r >= want.size() ? "the run" : "the reference") << " has: '"
         << (r >= want.size() ? got[r] : want[r]) << "'";
      return os.str();
    }
    if (want[r] == got[r]) continue;
    const auto a = split(want[r], ',');
    const auto b = split(got[r], ',');
    os << "line " << r + 1 << " (tick " << a.front() << ")";
    for (std::size_t c = 0; c < std::max(a.size(), b.size()); ++c) {
      const std::string x = c < a.size() ? a[c] : "<none>";
      const std::string y = c < b.size() ? b[c] : "<none>";
      if (x == y) continue;
      os << ", column " << c + 1 << " (" << (c < header.size() ? header[c] : "?")
         << "): reference '" << x << "', run '" << y << "'";
      break;
    }
    os << "\n  reference: " << want[r] << "\n  run:       " << got[r];
    return os.str();
  }
  return "the files differ in bytes no line shows (line endings?)";
}

bool regenerating() {
  const char* v = std::getenv("DMU_GOLDEN_REGENERATE");
  return v && std::string(v) == "1";
}

class Golden : public ProcessTest {
 public:
  explicit Golden(Case c) : case_(std::move(c)) {}

  void TestBody() override {
    if (regenerating() && case_.reference != case_.name)
      GTEST_SKIP() << "compared with " << case_.reference
                   << "'s references, which it does not write";
    // Lockstep repeats itself only while every agent answers every tick it is due: an agent
    // the machine starves past its liveliness lease (1 s) or agent_timeout (2 s) is lost or
    // late, and the session goes on without its contribution, by design. Such a run says
    // nothing about the code; it is named, and the session run again (3 tries).
    std::string unclean;
    for (int attempt = 1; attempt <= kAttempts; ++attempt) {
      const fs::path dir = dir_ / ("run-" + std::to_string(attempt));
      run(dir);
      if (HasFatalFailure()) return;
      unclean = timing_events(dir / "run" / "events.log");
      if (unclean.empty()) return compare(dir / "run");
      std::cout << "attempt " << attempt << " is not a clean lockstep run (an agent was lost or "
                << "late; the machine is loaded?; files in " << dir
                << ", removed if the test passes):\n"
                << unclean;
    }
    FAIL() << kAttempts << " runs in a row lost an agent or waited for a late one, the last:\n"
           << unclean;
  }

 private:
  static constexpr int kAttempts = 3;

  // The events of a run that depend on the machine's timing, one a line.
  static std::string timing_events(const fs::path& events) {
    std::istringstream in(read_file(events));
    std::string out;
    for (std::string line; std::getline(in, line);) {
      const auto tab = line.find('\t');
      if (tab == std::string::npos) continue;
      const std::string kind = line.substr(tab + 1, line.find('\t', tab + 1) - tab - 1);
      if (kind == "agent-lost" || kind == "agent-late") out += "  " + line + "\n";
    }
    return out;
  }

  // One session of the case: its agents, then the blackboard, results in dir/run.
  void run(const fs::path& dir) {
    fs::create_directories(dir);
    const std::string domain = std::to_string(domain_);
    std::vector<std::string> scenario_args;
    if (case_.scenario.starts_with("builtin:"))
      scenario_args = {"--builtin", case_.scenario.substr(8)};
    else
      scenario_args = {(kRoot / case_.scenario).string()};
    scenario_args.insert(scenario_args.end(), case_.options.begin(), case_.options.end());

    // The agents as deploy/run-scenario.sh starts them: what the scenario lists.
    std::vector<std::string> list = {DMU_BLACKBOARD_EXE};
    list.insert(list.end(), scenario_args.begin(), scenario_args.end());
    list.push_back("--print-agents");
    Process lister(list, dir / "agents.txt");
    ASSERT_EQ(lister.wait_exit(30s), 0) << lister.output();
    std::vector<std::unique_ptr<Process>> agents;
    std::istringstream lines(lister.output());
    std::size_t operators = 0;
    for (std::string kind, id; lines >> kind >> id;) {
      const fs::path out = dir / (id + ".out");
      if (kind == "operator") {
        const auto rec = case_.replay.find(id);
        ASSERT_NE(rec, case_.replay.end()) << "cases.txt:" << case_.line << ": the operator '" << id
                                           << "' needs a recording (replay:" << id << "=FILE)";
        ++operators;
        agents.push_back(std::make_unique<Process>(
            std::vector<std::string>{DMU_OPERATOR_EXE, "--id", id, "--domain", domain, "--replay",
                                     (kRoot / rec->second).string(), "--quiet"},
            out));
      } else {
        agents.push_back(
            std::make_unique<Process>(std::vector<std::string>{DMU_AGENT_EXE, kind, "--id", id,
                                                               "--domain", domain, "--quiet"},
                                      out));
      }
    }
    ASSERT_FALSE(agents.empty()) << lister.output();
    ASSERT_EQ(operators, case_.replay.size())
        << "cases.txt:" << case_.line << ": a recording for an operator the scenario lacks";

    std::vector<std::string> argv = {DMU_BLACKBOARD_EXE};
    argv.insert(argv.end(), scenario_args.begin(), scenario_args.end());
    argv.insert(argv.end(),
                {"--domain", domain, "--results", (dir / "run").string(), "--progress", "1"});
    Process bb(argv, dir / "blackboard.out");
    const auto code = bb.wait_exit(150s);
    ASSERT_TRUE(code) << "still running after 150 s\n" << bb.output();
    for (auto& a : agents) a->wait_exit(10s);  // they leave with the session
    ASSERT_TRUE(fs::exists(dir / "run" / "trajectory.csv")) << bb.output();
    ASSERT_TRUE(fs::exists(dir / "run" / "events.log")) << bb.output();
    // A lost agent may change the verdict too: the exit code is checked on a clean run only.
    if (timing_events(dir / "run" / "events.log").empty()) {
      EXPECT_EQ(*code, case_.exit_code) << "cases.txt:" << case_.line << "\n" << bb.output();
    }
  }

  // The run's trajectory.csv and view.csv against the references (or written as them).
  void compare(const fs::path& results) {
    for (const std::string kind : {"trajectory", "view"}) {
      const fs::path produced = results / (kind + ".csv");
      const fs::path reference = kGolden / (case_.reference + "." + kind + ".csv");
      if (regenerating()) {
        if (fs::exists(produced))
          fs::copy_file(produced, reference, fs::copy_options::overwrite_existing);
        else
          fs::remove(reference);
        continue;
      }
      ASSERT_EQ(fs::exists(produced), fs::exists(reference))
          << (fs::exists(reference) ? "no " + produced.string() + " was written, but "
                                    : "no reference " + reference.string() + " for ")
          << produced.filename() << " exists (tests/golden/regenerate.sh writes them)";
      if (!fs::exists(reference)) continue;
      const std::string diff = first_difference(read_file(reference), read_file(produced));
      EXPECT_TRUE(diff.empty()) << produced.filename() << " differs from " << reference << ": "
                                << diff;
    }
  }

  Case case_;
};

}  // namespace
}  // namespace dmu::test

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // glibc's libm picks FMA/AVX2 variants of sin, cos, exp, log, pow, atan2, acos... by the CPU
  // (ifunc), and they round differently in the last bit now and then: on this machine 3 of the
  // cases differ with them off. The sessions run on the baseline x86-64 variants, which every
  // x86-64 CPU executes alike, so that the references do not depend on the CPU they came from.
  std::string tunables = "glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4";
  if (const char* t = std::getenv("GLIBC_TUNABLES"); t && *t)
    tunables = std::string(t) + ":" + tunables;
  setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
  try {
    for (auto& c : dmu::test::read_cases(dmu::test::kGolden / "cases.txt")) {
      // A '-' would split a --gtest_filter (ctest runs each test through one).
      std::string test = c.name;
      for (char& ch : test)
        if (ch == '-') ch = '_';
      ::testing::RegisterTest(
          "Golden", test.c_str(), nullptr, nullptr, __FILE__, __LINE__,
          [c]() -> dmu::test::ProcessTest* { return new dmu::test::Golden(c); });
    }
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return RUN_ALL_TESTS();
}
