#include "dmu/launch/session.hpp"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <fstream>
#include <iterator>
#include <set>

#include "dmu/common/yaml_fields.hpp"

namespace dmu::launch {

std::string_view to_string(RestartPolicy p) {
  switch (p) {
    case RestartPolicy::Never:
      return "never";
    case RestartPolicy::OnFailure:
      return "on-failure";
    case RestartPolicy::Always:
      return "always";
  }
  return "never";
}

namespace {

constexpr int kMaxDomain = 232;         // what --domain of every executable accepts
constexpr double kMaxBackoff = 3600.0;  // s; beyond an hour a restart is no longer a restart
constexpr double kMaxRestarts = 1e6;

class Parser : public common::YamlFields {
 public:
  Parser(std::string source, std::filesystem::path base_dir)
      : YamlFields(std::move(source)), base_dir_(std::move(base_dir)) {}

  // Names become log file names and columns of the status table: keep them plain and short.
  std::string identifier(const YAML::Node& n, const std::string& what) const {
    auto s = YamlFields::identifier(n, what, 64);
    if (!std::isalnum(static_cast<unsigned char>(s[0])))
      fail(n, what + " '" + s + "' must start with a letter or a digit");
    return s;
  }

  Session parse(const std::string& yaml_text) {
    try {
      return parse_document(yaml_text);
    } catch (const common::YamlError& e) {
      throw SessionError(e.what());
    }
  }

  std::vector<std::string> words(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() == 0)
      fail(n, what + " must be a non-empty list of words, e.g. [dmu-agent, attraction]");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const YAML::Node w = n[i];
      const std::string item = what + "[" + std::to_string(i) + "]";
      if (w.IsNull()) fail(w, item + " is empty; quote an empty argument: \"\"");
      if (!w.IsScalar()) fail(w, item + " must be a single word (a string), not a list or mapping");
      if (i == 0 && w.Scalar().empty()) fail(w, item + ", the program, must not be empty");
      out.push_back(w.Scalar());
    }
    return out;
  }

  Restart restart(const YAML::Node& n, const std::string& proc) const {
    const std::string what = "restart of process '" + proc + "'";
    Restart r;
    const auto policy = [&](const YAML::Node& p) {
      const auto s = text(p, what);
      if (s == "never") return RestartPolicy::Never;
      if (s == "on-failure") return RestartPolicy::OnFailure;
      if (s == "always") return RestartPolicy::Always;
      fail(p, what + " must be never, on-failure or always, not '" + s + "'");
    };
    if (n.IsScalar()) {
      r.policy = policy(n);
      return r;
    }
    if (!n.IsMap())
      fail(n, what +
                  " must be never, on-failure, always or {policy: ..., backoff: [MIN, MAX], "
                  "max_restarts: N}");
    only_keys(n, {"policy", "backoff", "max_restarts"}, what);
    r.policy = policy(require(n, "policy", what, "never, on-failure or always"));
    if (const auto b = n["backoff"]) {
      if (!b.IsSequence() || b.size() != 2)
        fail(b, "backoff of process '" + proc +
                    "' must be [MIN, MAX]: the first delay and the largest, in seconds");
      r.backoff_initial = number(b[0], "backoff MIN of process '" + proc + "'");
      r.backoff_max = number(b[1], "backoff MAX of process '" + proc + "'");
      if (r.backoff_initial <= 0.0)
        fail(b[0], "backoff MIN of process '" + proc + "' must be > 0 seconds");
      if (r.backoff_max < r.backoff_initial)
        fail(b[1], "backoff MAX of process '" + proc + "' must be >= MIN (" + b[0].Scalar() + ")");
      if (r.backoff_max > kMaxBackoff)
        fail(b[1], "backoff MAX of process '" + proc + "' must be at most 3600 seconds");
    }
    if (const auto m = n["max_restarts"])
      r.max_restarts = static_cast<std::uint32_t>(
          whole(m, "max_restarts of process '" + proc + "'", 0, kMaxRestarts));
    if (r.policy == RestartPolicy::Never && (n["backoff"] || n["max_restarts"]))
      fail(n, what +
                  " is never: backoff and max_restarts would not apply; drop them or pick "
                  "on-failure or always");
    return r;
  }

  Session parse_document(const std::string& yaml_text) {
    const YAML::Node root = load(yaml_text);
    if (!root.IsMap()) fail(root, "a session file must be a YAML mapping (name:, processes:, ...)");
    only_keys(root, {"name", "domain", "profile", "hosts", "processes", "stop_when"},
              "the session");
    Session s;
    s.source = source();
    s.base_dir = base_dir_;
    s.name = identifier(require(root, "name", "the session"), "the session's name");
    if (const auto d = root["domain"])
      s.domain = static_cast<int>(whole(d, "domain", 0, kMaxDomain));
    if (const auto p = root["profile"]) {
      const std::filesystem::path file = text(p, "profile");
      s.profile = file.is_absolute() ? file : base_dir_ / file;
      s.profile = s.profile->lexically_normal();
      s.profile_where = where(p);
    }

    s.hosts["local"] = Host{"local", {}};
    if (const auto hosts = root["hosts"]) {
      if (!hosts.IsMap())
        fail(hosts, "hosts must be a mapping of host names to {wrap: [COMMAND...]}");
      std::set<std::string> seen;
      for (const auto& kv : hosts) {
        const auto name = identifier(kv.first, "a host name");
        if (name == "local")
          fail(kv.first, "'local' is this machine as it is; give the host another name");
        if (!seen.insert(name).second)
          fail(kv.first, "host '" + name + "' is given twice; keep one");
        only_keys(kv.second, {"wrap"}, "host '" + name + "'");
        Host h{name, words(require(kv.second, "wrap", "host '" + name + "'",
                                   "the command prefix, e.g. [ip, netns, exec, NS] or [ssh, HOST]"),
                           "wrap of host '" + name + "'")};
        s.hosts[name] = std::move(h);
      }
    }

    const auto procs = require(root, "processes", "the session", "the list of processes to run");
    if (!procs.IsSequence() || procs.size() == 0)
      fail(procs, "processes must be a non-empty list of {name: ..., run: [...]}");
    std::map<std::string, YAML::Node> names;
    for (const auto& p : procs) {
      only_keys(p, {"name", "run", "host", "restart"}, "a process");
      ProcessSpec spec;
      spec.name = identifier(require(p, "name", "a process"), "a process name");
      if (spec.name == "dmu-launch")
        fail(p["name"], "'dmu-launch' is the launcher's own log (dmu-launch.log); rename it");
      if (names.contains(spec.name))
        fail(p["name"], "two processes named '" + spec.name + "' (the other at " +
                            where(names[spec.name]) + "); names must differ");
      names[spec.name] = p["name"];
      const auto run =
          require(p, "run", "process '" + spec.name + "'", "the program and its arguments");
      spec.run = words(run, "run of process '" + spec.name + "'");
      spec.where = where(run);
      if (const auto h = p["host"]) {
        spec.host = text(h, "host of process '" + spec.name + "'");
        if (!s.hosts.contains(spec.host)) {
          std::string list;
          for (const auto& [n, _] : s.hosts) list += (list.empty() ? "" : ", ") + n;
          fail(h, "process '" + spec.name + "' names an unknown host '" + spec.host +
                      "' (there are: " + list + "; define others under hosts:)");
        }
      }
      if (const auto r = p["restart"]) spec.restart = restart(r, spec.name);
      s.processes.push_back(std::move(spec));
    }

    const auto stop = require(root, "stop_when", "the session",
                              "the process whose exit ends the session, e.g. the blackboard");
    s.stop_when = text(stop, "stop_when");
    if (!names.contains(s.stop_when)) {
      std::string list;
      for (const auto& [n, _] : names) list += (list.empty() ? "" : ", ") + n;
      fail(stop, "stop_when names no process: '" + s.stop_when + "' (there are: " + list + ")");
    }
    for (const auto& p : s.processes)
      if (p.name == s.stop_when && p.restart.policy == RestartPolicy::Always &&
          !p.restart.max_restarts)
        fail(stop, "stop_when '" + s.stop_when +
                       "' restarts always without max_restarts: the session could never end; "
                       "give it on-failure, never or a max_restarts");
    return s;
  }

 private:
  std::filesystem::path base_dir_;
};

bool has_slash(const std::string& s) {
  return s.find('/') != std::string::npos;
}

}  // namespace

Session parse_session(const std::string& text, const std::string& source,
                      const std::filesystem::path& base_dir) {
  return Parser(source, base_dir).parse(text);
}

Session load_session(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw SessionError(file.string() + ": cannot open the session file");
  const std::string text(std::istreambuf_iterator<char>(in), {});
  return parse_session(text, file.string(), std::filesystem::absolute(file).parent_path());
}

const std::map<std::string, std::string>& known_executables() {
  static const std::map<std::string, std::string> m = {{"dmu-blackboard", "blackboard_server"},
                                                       {"dmu-agent", "agents"},
                                                       {"dmu-operator", "operator_bridge"},
                                                       {"dmu-ctl", "control"},
                                                       {"dmu-viewer", "viewer"},
                                                       {"dmu-launch", "launcher"},
                                                       {"dmu-fake-spacenavd", "tests/operator"}};
  return m;
}

FileChecks real_file_checks() {
  return {[](const std::filesystem::path& p) {
            return std::filesystem::is_regular_file(p) && ::access(p.c_str(), X_OK) == 0;
          },
          [](const std::filesystem::path& p) {
            return std::filesystem::is_regular_file(p) && ::access(p.c_str(), R_OK) == 0;
          }};
}

std::vector<Command> plan_session(const Session& s, const Layout& layout, const Environment& env,
                                  const FileChecks& files) {
  if (s.profile && !files.readable(*s.profile))
    throw SessionError(s.profile_where + ": profile " + s.profile->string() +
                       " is not a readable file (relative paths are taken from the session "
                       "file's folder)");
  std::vector<Command> out;
  for (const auto& p : s.processes) {
    const Host& host = s.host_of(p);
    std::string program = p.run[0];
    const auto known = known_executables().find(program);
    if (known != known_executables().end()) {
      // The build tree first (a build's own executables belong together), then beside
      // dmu-launch, as in an installed bin/.
      const auto built = (layout.build_root / known->second / program).lexically_normal();
      const auto beside = (layout.launcher_dir / program).lexically_normal();
      if (files.executable(built))
        program = built.string();
      else if (files.executable(beside))
        program = beside.string();
      else
        throw SessionError(p.where + ": " + known->first + " is not built: neither " +
                           built.string() + " nor " + beside.string() +
                           " exists (cmake --build BUILD --target " + known->first + ")");
    } else if (program.starts_with("dmu-") && !has_slash(program)) {
      std::string list;
      for (const auto& [n, _] : known_executables()) list += (list.empty() ? "" : ", ") + n;
      throw SessionError(p.where + ": unknown executable '" + program + "' (the project's are: " +
                         list + "); give a path (with a '/') for another program");
    } else if (has_slash(program)) {
      std::filesystem::path path = program;
      if (path.is_relative()) path = (s.base_dir / path).lexically_normal();
      program = path.string();
      // Only here can a missing file be told before the start; a wrapper (ssh) may see
      // another file system.
      if (host.wrap.empty() && !files.executable(path))
        throw SessionError(p.where + ": " + program +
                           " is not an executable file (relative paths are taken from the "
                           "session file's folder)");
    }

    Command c;
    std::vector<std::pair<std::string, std::string>> vars = {
        {"DMU_DOMAIN", std::to_string(env.domain)}};
    if (env.profile) vars.emplace_back("DMU_DDS_PROFILE", *env.profile);
    if (!host.wrap.empty()) {
      c.argv = host.wrap;
      c.argv.emplace_back("env");
      for (const auto& [k, v] : vars) c.argv.push_back(k + "=" + v);
    }
    c.argv.push_back(program);
    c.argv.insert(c.argv.end(), p.run.begin() + 1, p.run.end());
    c.env = std::move(vars);
    out.push_back(std::move(c));
  }
  return out;
}

std::string shell_line(const std::vector<std::string>& argv) {
  std::string out;
  for (const auto& a : argv) {
    if (!out.empty()) out += ' ';
    bool plain = !a.empty();
    for (char ch : a)
      if (!(std::isalnum(static_cast<unsigned char>(ch)) ||
            std::string_view("-_./=:,+@%").find(ch) != std::string_view::npos))
        plain = false;
    if (plain) {
      out += a;
      continue;
    }
    out += '\'';
    for (char ch : a) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    out += '\'';
  }
  return out;
}

}  // namespace dmu::launch
