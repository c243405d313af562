#pragma once
// Starting real processes in integration tests: fork/exec with output to a file, signals,
// bounded waits. Every wait has a deadline so that a broken build fails, never hangs.

#include <fcntl.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace dmu::test {

class Process {
 public:
  // `input`: a file (or FIFO) for the process's standard input; empty: the test's own.
  Process(std::vector<std::string> argv, const std::filesystem::path& output,
          std::vector<std::string> env = {}, const std::filesystem::path& input = {})
      : output_(output) {
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      if (!input.empty()) {
        const int in = ::open(input.c_str(), O_RDONLY);
        if (in < 0) std::_Exit(126);
        dup2(in, 0);
      }
      FILE* f = std::fopen(output.c_str(), "w");
      if (f) {
        dup2(fileno(f), 1);
        dup2(fileno(f), 2);
      }
      for (const auto& e : env) putenv(const_cast<char*>(e.c_str()));
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      std::_Exit(127);
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() {
    if (running()) {
      kill(SIGKILL);
      wait_exit(std::chrono::seconds(5));
    }
  }

  pid_t pid() const { return pid_; }
  void kill(int sig) const { ::kill(pid_, sig); }

  bool running() {
    if (exit_code_) return false;
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return false;
    }
    return r == 0;
  }

  // The exit code (128 + signal when killed), or nullopt if still running at the deadline.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return exit_code_;
  }

  std::string output() const {
    std::ifstream in(output_);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
  }

  // Waits until the output contains `text` (at least `count` times).
  bool wait_output(const std::string& text, std::chrono::milliseconds timeout, int count = 1) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (occurrences(output(), text) >= count) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  static int occurrences(const std::string& hay, const std::string& needle) {
    int n = 0;
    for (auto pos = hay.find(needle); pos != std::string::npos; pos = hay.find(needle, pos + 1))
      ++n;
    return n;
  }

 private:
  pid_t pid_ = -1;
  std::filesystem::path output_;
  std::optional<int> exit_code_;
};

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// A DDS domain of its own for a test, held by a lock file in /tmp while the lease lives, so
// that tests running in parallel never meet. Domains 20-79 and 215-232, whose UDP ports
// (7400 + 250 d + ...) lie outside Linux's ephemeral range 32768-60999, where any process's
// outgoing socket may hold them (docs/architecture.md); deploy/run-scenario.sh uses 1-19,
// bench/run 80-99. A lock whose owner process is gone is taken over.
class DomainLease {
 public:
  explicit DomainLease(const std::string& test_name) {
    std::vector<int> domains;
    for (int d = 20; d < 80; ++d) domains.push_back(d);
    for (int d = 215; d <= 232; ++d) domains.push_back(d);
    const std::size_t start = std::hash<std::string>{}(test_name) % domains.size();
    for (std::size_t k = 0; k < domains.size(); ++k) {
      const int d = domains[(start + k) % domains.size()];
      const std::string path = "/tmp/dmu-test-domain-" + std::to_string(d) + ".lock";
      for (int attempt = 0; attempt < 2; ++attempt) {
        // The lock appears with its owner's pid already in it (written to a file of our own,
        // then linked into place, which fails if the lock exists): a lock seen half-written
        // would look stale, and two tests would share the domain.
        const std::string mine = path + "." + std::to_string(getpid());
        { std::ofstream(mine, std::ios::trunc) << getpid(); }
        const bool taken = ::link(mine.c_str(), path.c_str()) == 0;
        std::filesystem::remove(mine);
        if (taken) {
          domain_ = d;
          path_ = path;
          return;
        }
        std::ifstream in(path);
        pid_t owner = 0;
        if (!(in >> owner) || (::kill(owner, 0) != 0 && errno == ESRCH))
          std::filesystem::remove(path);  // stale: its test died
        else
          break;
      }
    }
    throw std::runtime_error("no free DDS domain for the test");
  }
  ~DomainLease() {
    if (!path_.empty()) std::filesystem::remove(path_);
  }
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  int domain() const { return domain_; }

 private:
  int domain_ = -1;
  std::string path_;
};

}  // namespace dmu::test
