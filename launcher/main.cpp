// dmu-launch: starts a whole session from one file — which processes, on which host, with
// which restart policy — supervises it and stops all of it cleanly.

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <streambuf>

#include "dmu/launch/posix_system.hpp"
#include "dmu/launch/session.hpp"
#include "dmu/launch/supervisor.hpp"

namespace {

namespace fs = std::filesystem;

// The launcher's lines go to the terminal and to LOGDIR/dmu-launch.log alike.
class TeeBuf : public std::streambuf {
 public:
  TeeBuf(std::streambuf* a, std::streambuf* b) : a_(a), b_(b) {}

 protected:
  int overflow(int ch) override {
    if (ch == traits_type::eof()) return traits_type::not_eof(ch);
    const auto c = traits_type::to_char_type(ch);
    a_->sputc(c);
    b_->sputc(c);
    return ch;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    a_->sputn(s, n);
    b_->sputn(s, n);
    return n;
  }
  int sync() override { return a_->pubsync() | b_->pubsync(); }

 private:
  std::streambuf* a_;
  std::streambuf* b_;
};

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

// Where the build tree is, from where this executable is: known through /proc/self/exe, so
// that dmu-launch finds the dmu-agent built with it from any working directory.
dmu::launch::Layout layout() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) self = fs::absolute("dmu-launch");
  const fs::path dir = self.parent_path();
  return {(dir / DMU_LAUNCH_TO_BUILD_ROOT).lexically_normal(), dir};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-launch: starts a whole session from one file (SESSION.yaml: which processes, their\n"
      "arguments, on which host, each with a restart policy; launcher/README.md),\n"
      "restarts what fails with backoff, shows the status of every process, cleans Fast DDS\n"
      "shared-memory leftovers of killed processes, and stops everything cleanly on Ctrl-C,\n"
      "SIGTERM or when the session's stop_when process exits.\n\n"
      "Each process's output goes to LOGDIR/NAME.log, the launcher's lines also to\n"
      "LOGDIR/dmu-launch.log. Every process gets DMU_DOMAIN (the session's domain, else\n"
      "$DMU_DOMAIN, else the first of 1-19 free on this host) and, with a profile,\n"
      "DMU_DDS_PROFILE.\n\n"
      "Exit codes: stop_when's exit code (128 + N if signal N ended it), 1 on an error of the\n"
      "launcher or the session file, 130 when interrupted (SIGINT, SIGTERM, SIGHUP)."};
  std::string file;
  std::string logs;
  double status_interval = 5.0;
  double stop_timeout = 5.0;
  bool check = false;
  app.add_option("session", file, "the session file (YAML)")->required();
  app.add_option("--logs", logs, "folder for the logs (default: results/launch-<name>-<date>)");
  app.add_option("--status-interval", status_interval,
                 "the status table is printed when a process changes state, at most once every "
                 "this many seconds (0: at every change)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--stop-timeout", stop_timeout,
                 "seconds from SIGTERM to SIGKILL when the session stops")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_flag("--check", check,
               "validate the session file, print each process's command and exit");
  CLI11_PARSE(app, argc, argv);

  using namespace dmu::launch;
  Session session;
  std::vector<Command> commands;
  std::optional<DomainLock> lease;
  Environment env;
  std::string domain_from;
  try {
    session = load_session(file);
    if (session.domain) {
      env.domain = *session.domain;
      domain_from = "from the session file";
    } else if (const char* d = std::getenv("DMU_DOMAIN"); d && *d) {
      char* end = nullptr;
      const long v = std::strtol(d, &end, 10);
      if (*end != '\0' || v < 0 || v > 232) {
        std::cerr << "dmu-launch: DMU_DOMAIN='" << d << "' is not a DDS domain (0-232)\n";
        return 1;
      }
      env.domain = static_cast<int>(v);
      domain_from = "from $DMU_DOMAIN";
    } else if (!check) {
      lease = DomainLock::acquire();
      if (!lease) {
        std::cerr << "dmu-launch: DDS domains 1-19 are all in use on this host; give domain: in "
                     "the session file or set DMU_DOMAIN\n";
        return 1;
      }
      env.domain = lease->domain();
      domain_from = "free on this host";
    }
    if (session.profile)
      env.profile = session.profile->string();
    else if (const char* p = std::getenv("DMU_DDS_PROFILE"); p && *p)
      env.profile = p;
    commands = plan_session(session, layout(), env, real_file_checks());
  } catch (const SessionError& e) {
    std::cerr << "dmu-launch: " << e.what() << "\n";
    return 1;
  }

  if (check) {
    std::cout << file << ": ok (" << session.processes.size() << " processes, DDS domain "
              << (domain_from.empty() ? "to be chosen at the launch"
                                      : std::to_string(env.domain) + " " + domain_from)
              << ", stop when " << session.stop_when << " exits)\n";
    for (std::size_t i = 0; i < commands.size(); ++i) {
      const auto& p = session.processes[i];
      std::cout << "  " << p.name << " on " << p.host << " (restart " << to_string(p.restart.policy)
                << "): " << shell_line(commands[i].argv) << "\n";
    }
    return 0;
  }

  const fs::path log_dir =
      logs.empty() ? fs::path("results") / ("launch-" + session.name + "-" + timestamp())
                   : fs::path(logs);
  std::error_code ec;
  fs::create_directories(log_dir, ec);
  std::ofstream launch_log(log_dir / "dmu-launch.log", std::ios::app);
  if (ec || !launch_log) {
    std::cerr << "dmu-launch: cannot write the logs in " << log_dir.string()
              << (ec ? ": " + ec.message() : "") << " (--logs DIR picks another folder)\n";
    return 1;
  }
  TeeBuf tee(std::cout.rdbuf(), launch_log.rdbuf());
  std::ostream out(&tee);
  out << "dmu-launch: session " << session.name << " (" << file << "): " << session.processes.size()
      << " processes on DDS domain " << env.domain << " (" << domain_from << ")"
      << (env.profile ? ", profile " + *env.profile : "") << "; logs in " << log_dir.string()
      << "/\n"
      << std::flush;

  PosixSystem system(log_dir);
  SupervisorOptions options;
  options.status_interval = status_interval;
  options.stop_timeout = stop_timeout;
  Supervisor supervisor(session, std::move(commands), system, out, options);
  return supervisor.run();
}
