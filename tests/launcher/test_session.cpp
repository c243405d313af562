// The session file of dmu-launch: what it means, and an error with file:line:col for each
// mistake; the commands a session implies.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <set>

#include "dmu/launch/posix_system.hpp"
#include "dmu/launch/session.hpp"

namespace dmu::launch {
namespace {

namespace fs = std::filesystem;

Session parse(const std::string& text) {
  return parse_session(text, "s.yaml", "/sessions");
}

// The message of the error `text` gives; "" if it parses.
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const SessionError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR(text, expected)                                                 \
  do {                                                                               \
    const std::string message_ = error_of(text);                                     \
    EXPECT_NE(message_.find(expected), std::string::npos)                            \
        << "expected '" << (expected) << "'\n     got '" << message_ << "'\n for:\n" \
        << (text);                                                                   \
  } while (0)

const std::string kMinimal =
    "name: s\n"
    "processes:\n"
    "  - {name: bb, run: [dmu-blackboard]}\n"
    "stop_when: bb\n";

TEST(SessionFile, TheReadmeExampleMeansWhatItSays) {
  const Session s = parse(
      "name: trap-local\n"
      "domain: 42\n"
      "profile: ../dds/unicast-peers.xml\n"
      "hosts:\n"
      "  h2: {wrap: [ip, netns, exec, dmu-h2]}\n"
      "processes:\n"
      "  - {name: blackboard, run: [dmu-blackboard, --mode, realtime], host: local, restart: "
      "never}\n"
      "  - {name: attraction, run: [dmu-agent, attraction, --id, attraction], host: h2,\n"
      "     restart: {policy: always, backoff: [0.2, 5], max_restarts: 20}}\n"
      "stop_when: blackboard\n");
  EXPECT_EQ(s.name, "trap-local");
  EXPECT_EQ(s.domain, 42);
  EXPECT_EQ(s.profile, fs::path("/dds/unicast-peers.xml"));  // against the file's folder
  ASSERT_EQ(s.hosts.size(), 2u);
  EXPECT_TRUE(s.hosts.at("local").wrap.empty());
  EXPECT_EQ(s.hosts.at("h2").wrap, (std::vector<std::string>{"ip", "netns", "exec", "dmu-h2"}));
  ASSERT_EQ(s.processes.size(), 2u);
  const auto& bb = s.processes[0];
  EXPECT_EQ(bb.name, "blackboard");
  EXPECT_EQ(bb.run, (std::vector<std::string>{"dmu-blackboard", "--mode", "realtime"}));
  EXPECT_EQ(bb.restart.policy, RestartPolicy::Never);
  EXPECT_EQ(bb.where, "s.yaml:7:29");
  const auto& a = s.processes[1];
  EXPECT_EQ(a.host, "h2");
  EXPECT_EQ(a.restart.policy, RestartPolicy::Always);
  EXPECT_DOUBLE_EQ(a.restart.backoff_initial, 0.2);
  EXPECT_DOUBLE_EQ(a.restart.backoff_max, 5.0);
  EXPECT_EQ(a.restart.max_restarts, 20u);
  EXPECT_EQ(s.stop_when, "blackboard");
}

TEST(SessionFile, DefaultsAndShortForms) {
  const Session s = parse(
      "name: s\n"
      "processes:\n"
      "  - {name: bb, run: [dmu-blackboard, --tick-period, 0.05, --hold]}\n"
      "  - {name: a, run: [dmu-agent], restart: on-failure}\n"
      "  - {name: b, run: [dmu-agent], restart: always}\n"
      "  - {name: c, run: [dmu-agent, \"\"], restart: {policy: on-failure}}\n"
      "stop_when: bb\n");
  EXPECT_FALSE(s.domain);
  EXPECT_FALSE(s.profile);
  EXPECT_EQ(s.processes[0].host, "local");
  EXPECT_EQ(s.processes[0].restart.policy, RestartPolicy::Never);
  // Numbers stay as written: they are arguments.
  EXPECT_EQ(s.processes[0].run[2], "0.05");
  EXPECT_EQ(s.processes[1].restart.policy, RestartPolicy::OnFailure);
  EXPECT_EQ(s.processes[2].restart.policy, RestartPolicy::Always);
  EXPECT_DOUBLE_EQ(s.processes[3].restart.backoff_initial, 0.5);
  EXPECT_DOUBLE_EQ(s.processes[3].restart.backoff_max, 10.0);
  EXPECT_FALSE(s.processes[3].restart.max_restarts);
  EXPECT_EQ(s.processes[3].run[1], "");  // a quoted empty argument is one
}

TEST(SessionFile, SyntaxAndShape) {
  EXPECT_ERROR("name: [s\n", "s.yaml:2:1: YAML syntax error");
  EXPECT_ERROR("- a\n- b\n", "s.yaml:1:1: a session file must be a YAML mapping");
  EXPECT_ERROR(kMinimal + "restarts: 3\n",
               "s.yaml:5:1: unknown key 'restarts' in the session (allowed: domain, hosts, "
               "name, processes, profile, stop_when)");
  EXPECT_ERROR("name: s\nname: t\n", "s.yaml:2:1: 'name' is given twice in the session (first at line 1); keep one");
  EXPECT_ERROR("processes: []\n", "s.yaml:1:1: the session needs 'name'");
  EXPECT_ERROR("name: a b\n", "s.yaml:1:7: the session's name 'a b' may hold only letters");
  EXPECT_ERROR("name: _s\n", "s.yaml:1:7: the session's name '_s' must start with a letter");
  EXPECT_ERROR("name: \"\"\n", "s.yaml:1:7: the session's name must not be empty");
}

TEST(SessionFile, DomainAndProfile) {
  EXPECT_ERROR("domain: 4.5\n" + kMinimal,
               "s.yaml:1:9: domain must be a whole number from 0 to 232, not '4.5'");
  EXPECT_ERROR("domain: 233\n" + kMinimal,
               "s.yaml:1:9: domain must be a whole number from 0 to 232, not '233'");
  EXPECT_ERROR("domain: -1\n" + kMinimal, "s.yaml:1:9: domain must be a whole number");
  EXPECT_ERROR("domain: many\n" + kMinimal, "s.yaml:1:9: domain must be a number, not 'many'");
  EXPECT_ERROR("domain: .nan\n" + kMinimal, "s.yaml:1:9: domain must be a finite number");
  EXPECT_ERROR("domain: [1]\n" + kMinimal, "s.yaml:1:9: domain must be a number");
  EXPECT_ERROR("profile: [a.xml]\n" + kMinimal, "s.yaml:1:10: profile must be a string");
  EXPECT_ERROR("profile: \"\"\n" + kMinimal, "s.yaml:1:10: profile must not be empty");
  EXPECT_EQ(parse("profile: /etc/p.xml\n" + kMinimal).profile, fs::path("/etc/p.xml"));
}

TEST(SessionFile, Hosts) {
  EXPECT_ERROR("hosts: [h2]\n" + kMinimal,
               "s.yaml:1:8: hosts must be a mapping of host names to {wrap: [COMMAND...]}");
  EXPECT_ERROR("hosts: {local: {wrap: [ssh, x]}}\n" + kMinimal,
               "s.yaml:1:9: 'local' is this machine as it is");
  EXPECT_ERROR("hosts:\n  h2: {wrap: [a]}\n  h2: {wrap: [b]}\n" + kMinimal,
               "s.yaml:3:3: host 'h2' is given twice");
  EXPECT_ERROR("hosts: {h2: {}}\n" + kMinimal,
               "s.yaml:1:13: host 'h2' needs 'wrap': the command prefix");
  EXPECT_ERROR("hosts: {h2: {wrap: []}}\n" + kMinimal,
               "s.yaml:1:20: wrap of host 'h2' must be a non-empty list of words");
  EXPECT_ERROR("hosts: {h2: {wrap: ssh h2}}\n" + kMinimal,
               "s.yaml:1:20: wrap of host 'h2' must be a non-empty list");
  EXPECT_ERROR("hosts: {h2: {wrap: [ssh, [h2]]}}\n" + kMinimal,
               "s.yaml:1:26: wrap of host 'h2'[1] must be a single word");
  EXPECT_ERROR("hosts: {h2: {wrap: [ssh], user: me}}\n" + kMinimal,
               "s.yaml:1:27: unknown key 'user' in host 'h2' (allowed: wrap)");
  EXPECT_ERROR("hosts: {h2: ssh}\n" + kMinimal, "s.yaml:1:13: host 'h2' must be a mapping");
  EXPECT_ERROR("hosts: {\"h 2\": {wrap: [ssh]}}\n" + kMinimal,
               "s.yaml:1:9: a host name 'h 2' may hold only letters");
}

TEST(SessionFile, Processes) {
  EXPECT_ERROR("name: s\nstop_when: a\n",
               "s.yaml:1:1: the session needs 'processes': the list of processes to run");
  EXPECT_ERROR("name: s\nprocesses: []\nstop_when: a\n",
               "s.yaml:2:12: processes must be a non-empty list");
  EXPECT_ERROR("name: s\nprocesses: {a: 1}\nstop_when: a\n",
               "s.yaml:2:12: processes must be a non-empty list");
  EXPECT_ERROR("name: s\nprocesses:\n  - dmu-agent\nstop_when: a\n",
               "s.yaml:3:5: a process must be a mapping");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: [x], cwd: /}\nstop_when: a\n",
               "s.yaml:3:25: unknown key 'cwd' in a process (allowed: host, name, restart, run)");
  EXPECT_ERROR("name: s\nprocesses:\n  - {run: [x]}\nstop_when: a\n",
               "s.yaml:3:5: a process needs 'name'");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a}\nstop_when: a\n",
               "s.yaml:3:5: process 'a' needs 'run': the program and its arguments");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: x}\nstop_when: a\n",
               "s.yaml:3:20: run of process 'a' must be a non-empty list of words");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: []}\nstop_when: a\n",
               "s.yaml:3:20: run of process 'a' must be a non-empty list of words");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: [x, {k: v}]}\nstop_when: a\n",
               "s.yaml:3:24: run of process 'a'[1] must be a single word");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: [x, ~]}\nstop_when: a\n",
               "s.yaml:3:24: run of process 'a'[1] is empty; quote an empty argument");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: [\"\"]}\nstop_when: a\n",
               "s.yaml:3:21: run of process 'a'[0], the program, must not be empty");
  EXPECT_ERROR(
      "name: s\nprocesses:\n  - {name: a, run: [x]}\n  - {name: a, run: [y]}\nstop_when: a\n",
      "s.yaml:4:12: two processes named 'a' (the other at s.yaml:3:12); names must differ");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: dmu-launch, run: [x]}\nstop_when: dmu-launch\n",
               "s.yaml:3:12: 'dmu-launch' is the launcher's own log");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a/b, run: [x]}\nstop_when: a\n",
               "s.yaml:3:12: a process name 'a/b' may hold only letters");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: [x], host: h9}\nstop_when: a\n",
               "s.yaml:3:31: process 'a' names an unknown host 'h9' (there are: local; define "
               "others under hosts:)");
}

TEST(SessionFile, Restart) {
  const auto with = [](const std::string& restart) {
    return "name: s\nprocesses:\n  - {name: bb, run: [x]}\n  - {name: a, run: [x], restart: " +
           restart + "}\nstop_when: bb\n";
  };
  EXPECT_ERROR(with("sometimes"),
               "s.yaml:4:34: restart of process 'a' must be never, on-failure or always, not "
               "'sometimes'");
  EXPECT_ERROR(with("[always]"), "s.yaml:4:34: restart of process 'a' must be never, on-failure");
  EXPECT_ERROR(with("{backoff: [1, 2]}"),
               "s.yaml:4:34: restart of process 'a' needs 'policy': never, on-failure or always");
  EXPECT_ERROR(with("{policy: always, delay: 1}"),
               "s.yaml:4:51: unknown key 'delay' in restart of process 'a' (allowed: backoff, "
               "max_restarts, policy)");
  EXPECT_ERROR(with("{policy: maybe}"),
               "s.yaml:4:43: restart of process 'a' must be never, on-failure or always, not "
               "'maybe'");
  EXPECT_ERROR(with("{policy: always, backoff: 1}"),
               "s.yaml:4:60: backoff of process 'a' must be [MIN, MAX]");
  EXPECT_ERROR(with("{policy: always, backoff: [1, 2, 3]}"),
               "s.yaml:4:60: backoff of process 'a' must be [MIN, MAX]");
  EXPECT_ERROR(with("{policy: always, backoff: [soon, 2]}"),
               "s.yaml:4:61: backoff MIN of process 'a' must be a number, not 'soon'");
  EXPECT_ERROR(with("{policy: always, backoff: [.nan, 2]}"),
               "s.yaml:4:61: backoff MIN of process 'a' must be a finite number, not '.nan'");
  EXPECT_ERROR(with("{policy: always, backoff: [1, .inf]}"),
               "s.yaml:4:64: backoff MAX of process 'a' must be a finite number, not '.inf'");
  EXPECT_ERROR(with("{policy: always, backoff: [0, 2]}"),
               "s.yaml:4:61: backoff MIN of process 'a' must be > 0 seconds");
  EXPECT_ERROR(with("{policy: always, backoff: [-1, 2]}"),
               "s.yaml:4:61: backoff MIN of process 'a' must be > 0 seconds");
  EXPECT_ERROR(with("{policy: always, backoff: [2, 1]}"),
               "s.yaml:4:64: backoff MAX of process 'a' must be >= MIN (2)");
  EXPECT_ERROR(with("{policy: always, backoff: [1, 7200]}"),
               "s.yaml:4:64: backoff MAX of process 'a' must be at most 3600 seconds");
  EXPECT_ERROR(with("{policy: always, max_restarts: -1}"),
               "s.yaml:4:65: max_restarts of process 'a' must be a whole number from 0 to");
  EXPECT_ERROR(with("{policy: always, max_restarts: 2.5}"),
               "s.yaml:4:65: max_restarts of process 'a' must be a whole number");
  EXPECT_ERROR(with("{policy: never, max_restarts: 2}"),
               "s.yaml:4:34: restart of process 'a' is never: backoff and max_restarts would "
               "not apply");
  EXPECT_EQ(parse(with("{policy: always, max_restarts: 0}")).processes[1].restart.max_restarts, 0u);
}

TEST(SessionFile, StopWhen) {
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: [x]}\n",
               "s.yaml:1:1: the session needs 'stop_when': the process whose exit ends the "
               "session");
  EXPECT_ERROR(
      "name: s\nprocesses:\n  - {name: a, run: [x]}\n  - {name: b, run: [x]}\n"
      "stop_when: blackboard\n",
      "s.yaml:5:12: stop_when names no process: 'blackboard' (there are: a, b)");
  EXPECT_ERROR("name: s\nprocesses:\n  - {name: a, run: [x], restart: always}\nstop_when: a\n",
               "s.yaml:4:12: stop_when 'a' restarts always without max_restarts: the session "
               "could never end");
  EXPECT_EQ(error_of("name: s\nprocesses:\n  - {name: a, run: [x], restart: {policy: always, "
                     "max_restarts: 3}}\nstop_when: a\n"),
            "");
}

TEST(SessionFile, AFileThatIsNotThereIsNamed) {
  try {
    load_session("/nonexistent/session.yaml");
    FAIL() << "no error";
  } catch (const SessionError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/session.yaml: cannot open the session file");
  }
}

// plan_session with a file system of the test's making.
struct Files {
  std::set<std::string> executables, readable;
  FileChecks checks() const {
    return {[this](const fs::path& p) { return executables.contains(p.string()); },
            [this](const fs::path& p) { return readable.contains(p.string()); }};
  }
};

const Layout kLayout{"/build", "/build/launcher"};

std::string plan_error(const Session& s, const Files& f, const Environment& env = {7, {}}) {
  try {
    plan_session(s, kLayout, env, f.checks());
  } catch (const SessionError& e) {
    return e.what();
  }
  return "";
}

TEST(Plan, ProjectExecutablesComeFromTheBuildTreeOrBesideTheLauncher) {
  const Session s = parse(
      "name: s\nprocesses:\n"
      "  - {name: bb, run: [dmu-blackboard, --hold]}\n"
      "  - {name: a, run: [dmu-agent, attraction, --id, a]}\n"
      "  - {name: v, run: [dmu-viewer]}\n"
      "  - {name: t, run: [sleep, 1]}\n"
      "  - {name: p, run: [bin/tool]}\n"
      "  - {name: q, run: [/opt/tool]}\n"
      "stop_when: bb\n");
  Files f;
  f.executables = {"/build/blackboard_server/dmu-blackboard",
                   "/build/agents/dmu-agent",
                   "/build/launcher/dmu-agent",
                   "/build/launcher/dmu-viewer",
                   "/sessions/bin/tool",
                   "/opt/tool"};
  const auto c = plan_session(s, kLayout, {7, std::string("/p.xml")}, f.checks());
  ASSERT_EQ(c.size(), 6u);
  EXPECT_EQ(c[0].argv,
            (std::vector<std::string>{"/build/blackboard_server/dmu-blackboard", "--hold"}));
  EXPECT_EQ(c[1].argv[0], "/build/agents/dmu-agent");  // the build tree wins
  EXPECT_EQ(c[2].argv[0], "/build/launcher/dmu-viewer");
  EXPECT_EQ(c[3].argv, (std::vector<std::string>{"sleep", "1"}));  // from PATH
  EXPECT_EQ(c[4].argv[0], "/sessions/bin/tool");  // against the session file's folder
  EXPECT_EQ(c[5].argv[0], "/opt/tool");
  for (const auto& cmd : c)
    EXPECT_EQ(cmd.env, (std::vector<std::pair<std::string, std::string>>{
                           {"DMU_DOMAIN", "7"}, {"DMU_DDS_PROFILE", "/p.xml"}}));
  EXPECT_EQ(known_executables().at("dmu-launch"), "launcher");
}

TEST(Plan, AWrappedHostGetsTheVariablesOnItsCommandLine) {
  const Session s = parse(
      "name: s\nhosts:\n  h2: {wrap: [ssh, -tt, me@h2]}\nprocesses:\n"
      "  - {name: a, run: [dmu-agent, head, --id, cone], host: h2}\n"
      "  - {name: b, run: [/there/only], host: h2}\n"
      "stop_when: a\n");
  Files f;
  f.executables = {"/build/agents/dmu-agent"};
  const auto c = plan_session(s, kLayout, {42, std::nullopt}, f.checks());
  EXPECT_EQ(c[0].argv,
            (std::vector<std::string>{"ssh", "-tt", "me@h2", "env", "DMU_DOMAIN=42",
                                      "/build/agents/dmu-agent", "head", "--id", "cone"}));
  // A path behind a wrapper is not checked here: it may be another machine's.
  EXPECT_EQ(c[1].argv.back(), "/there/only");
}

TEST(Plan, ProgramsThatAreNotThere) {
  Files none;
  EXPECT_EQ(plan_error(parse(kMinimal), none),
            "s.yaml:3:21: dmu-blackboard is not built: neither "
            "/build/blackboard_server/dmu-blackboard nor /build/launcher/dmu-blackboard "
            "exists (cmake --build BUILD --target dmu-blackboard)");
  EXPECT_NE(plan_error(parse("name: s\nprocesses:\n  - {name: a, run: [dmu-agnet, x]}\n"
                             "stop_when: a\n"),
                       none)
                .find("s.yaml:3:20: unknown executable 'dmu-agnet' (the project's are: dmu-agent, "
                      "dmu-blackboard, dmu-ctl"),
            std::string::npos);
  EXPECT_EQ(
      plan_error(parse("name: s\nprocesses:\n  - {name: a, run: [./tool]}\nstop_when: a\n"), none),
      "s.yaml:3:20: /sessions/tool is not an executable file (relative paths are taken "
      "from the session file's folder)");
  Files f;
  f.executables = {"/build/blackboard_server/dmu-blackboard"};
  EXPECT_EQ(plan_error(parse("profile: peers.xml\n" + kMinimal), f),
            "s.yaml:1:10: profile /sessions/peers.xml is not a readable file (relative paths "
            "are taken from the session file's folder)");
  f.readable = {"/sessions/peers.xml"};
  EXPECT_EQ(plan_error(parse("profile: peers.xml\n" + kMinimal), f), "");
}

TEST(Plan, ShellLinesReadBackAsTheArguments) {
  EXPECT_EQ(shell_line({"/a/b", "--x=1", "two words", "it's", ""}),
            "/a/b --x=1 'two words' 'it'\\''s' ''");
}

// The lease of deploy/run-scenario.sh's domains: a domain held is not given twice.
TEST(DomainLease, TakesTheFirstDomainNoOneHolds) {
  const fs::path dir = fs::temp_directory_path() / ("dmu-launch-lease-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    auto a = DomainLock::acquire(dir, 3, 5);
    ASSERT_TRUE(a);
    EXPECT_EQ(a->domain(), 3);
    auto b = DomainLock::acquire(dir, 3, 5);
    ASSERT_TRUE(b);
    EXPECT_EQ(b->domain(), 4);
    auto c = DomainLock::acquire(dir, 3, 5);
    ASSERT_TRUE(c);
    EXPECT_EQ(c->domain(), 5);
    EXPECT_FALSE(DomainLock::acquire(dir, 3, 5));
    b.reset();  // released: free again
    auto d = DomainLock::acquire(dir, 3, 5);
    ASSERT_TRUE(d);
    EXPECT_EQ(d->domain(), 4);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dmu::launch
