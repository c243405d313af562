#pragma once
// A session file (dmu-launch SESSION.yaml, format in launcher/README.md): which
// processes, with which arguments, on which host, with which restart policy. Parsing and the
// commands a session implies are pure logic; every error names file:line:col and what to fix.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dmu::launch {

class SessionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class RestartPolicy { Never, OnFailure, Always };
std::string_view to_string(RestartPolicy p);

struct Restart {
  RestartPolicy policy = RestartPolicy::Never;
  double backoff_initial = 0.5;               // s, the first delay; doubled after each quick exit
  double backoff_max = 10.0;                  // s, the delay never grows beyond it
  std::optional<std::uint32_t> max_restarts;  // none: no limit
};

struct Host {
  std::string name;
  std::vector<std::string> wrap;  // command prefix; empty for `local`
};

struct ProcessSpec {
  std::string name;
  std::vector<std::string> run;  // as written; run[0] is resolved by plan_session
  std::string host = "local";
  Restart restart;
  std::string where;  // "file:line:col" of `run`, for the errors plan_session finds
};

struct Session {
  std::string source;  // the file name, as given
  std::string name;
  std::optional<int> domain;
  std::optional<std::filesystem::path> profile;  // made absolute against the file's folder
  std::string profile_where;
  std::map<std::string, Host> hosts;  // always holds "local"
  std::vector<ProcessSpec> processes;
  std::string stop_when;
  std::filesystem::path base_dir;  // the session file's folder

  const Host& host_of(const ProcessSpec& p) const { return hosts.at(p.host); }
};

// `source` names the text in messages; relative paths (profile, run[0] with a '/') are taken
// against `base_dir`. Throws SessionError.
Session parse_session(const std::string& text, const std::string& source,
                      const std::filesystem::path& base_dir);
Session load_session(const std::filesystem::path& file);

// The project's executables and the build folder (relative to the build tree's root) each is
// built in: how `run: [dmu-agent, ...]` finds the one built with this dmu-launch.
const std::map<std::string, std::string>& known_executables();

struct Layout {
  std::filesystem::path build_root;    // the build tree dmu-launch was built in
  std::filesystem::path launcher_dir;  // the folder dmu-launch is in (an installed bin/)
};

struct Environment {
  int domain = 0;
  std::optional<std::string> profile;  // DMU_DDS_PROFILE, if any
};

// What to exec for one process: argv[0] is looked up in PATH if it holds no '/'.
struct Command {
  std::vector<std::string> argv;
  std::vector<std::pair<std::string, std::string>> env;  // set in the child's environment
};

struct FileChecks {
  std::function<bool(const std::filesystem::path&)> executable;
  std::function<bool(const std::filesystem::path&)> readable;
};
FileChecks real_file_checks();

// One command per process, in the session's order. A wrapped host gets the variables through
// `env VAR=...` after its prefix: ssh does not pass the environment on. Throws SessionError
// naming the process's `run` for a program that is not there.
std::vector<Command> plan_session(const Session& s, const Layout& layout, const Environment& env,
                                  const FileChecks& files);

// A command line as a shell would read it back (for logs and --check).
std::string shell_line(const std::vector<std::string>& argv);

}  // namespace dmu::launch
