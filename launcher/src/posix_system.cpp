#include "dmu/launch/posix_system.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

namespace dmu::launch {

namespace {

ExitStatus from_wait_status(int status) {
  return WIFSIGNALED(status) ? ExitStatus::killed(WTERMSIG(status))
                             : ExitStatus::exited(WEXITSTATUS(status));
}

std::string clock_time() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  return buf;
}

std::optional<std::filesystem::path> in_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const auto p = std::filesystem::path(dir.empty() ? "." : dir) / program;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return std::nullopt;
}

}  // namespace

PosixSystem::PosixSystem(std::filesystem::path log_dir) : log_dir_(std::move(log_dir)) {
  sigemptyset(&waited_);
  for (int s : {SIGCHLD, SIGINT, SIGTERM, SIGHUP}) sigaddset(&waited_, s);
  sigprocmask(SIG_BLOCK, &waited_, &old_mask_);
}

PosixSystem::~PosixSystem() {
  sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
}

double PosixSystem::now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

System::Start PosixSystem::start(const Command& command, const std::string& name, int run) {
  const auto log = log_dir_ / (name + ".log");
  {
    std::ofstream header(log, std::ios::app);
    header << "--- dmu-launch: run " << run << " of " << name << " at " << clock_time() << ": "
           << shell_line(command.argv) << "\n";
  }
  // The argument vector is made before fork. The launcher has a single thread, so the child
  // may still allocate (setenv) before exec.
  std::vector<std::string> argv = command.argv;
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const std::string log_path = log.string();
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0) return {-1, std::string("pipe: ") + std::strerror(errno)};
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipefd[0]);
    ::close(pipefd[1]);
    return {-1, std::string("fork: ") + std::strerror(errno)};
  }
  if (pid == 0) {
    ::close(pipefd[0]);
    // A group of its own: the stop's signals reach what it starts, and a Ctrl-C in the
    // terminal reaches only the launcher, which then stops everything in order.
    ::setpgid(0, 0);
    // Children die with the launcher, even with a SIGKILL of it.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(1);
    // The stop relies on SIGTERM and SIGINT doing something (a launcher started in the
    // background by a shell has them ignored, and ignored signals are inherited).
    ::signal(SIGTERM, SIG_DFL);
    ::signal(SIGINT, SIG_DFL);
    ::sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
    const int out = ::open(log_path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (out >= 0) {
      ::dup2(out, 1);
      ::dup2(out, 2);
    }
    if (in >= 0) ::dup2(in, 0);
    for (const auto& [k, v] : command.env) ::setenv(k.c_str(), v.c_str(), 1);
    ::execvp(args[0], args.data());
    const int e = errno;
    [[maybe_unused]] auto n = ::write(pipefd[1], &e, sizeof e);
    ::_exit(127);
  }
  ::close(pipefd[1]);
  ::setpgid(pid, pid);  // also here: a signal may come before the child has run
  int e = 0;
  ssize_t n;
  do n = ::read(pipefd[0], &e, sizeof e);
  while (n < 0 && errno == EINTR);
  ::close(pipefd[0]);
  if (n == sizeof e) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return {-1, "cannot run " + argv[0] + ": " + std::strerror(e)};
  }
  return {pid, {}};
}

void PosixSystem::signal(int pid, int sig) {
  if (::kill(-pid, sig) != 0) ::kill(pid, sig);
}

System::Wait PosixSystem::wait(double deadline) {
  for (;;) {
    int status = 0;
    const pid_t p = ::waitpid(-1, &status, WNOHANG);
    if (p > 0) return {Wait::Kind::Exited, p, from_wait_status(status), 0};
    const double left = deadline - now();
    if (left <= 0) return {};
    // An hour at most: the loop then looks again.
    const double wait_s = std::min(left, 3600.0);
    timespec ts;
    ts.tv_sec = static_cast<time_t>(wait_s);
    ts.tv_nsec = static_cast<long>((wait_s - std::floor(wait_s)) * 1e9);
    siginfo_t info;
    const int s = ::sigtimedwait(&waited_, &info, &ts);
    if (s == SIGINT || s == SIGTERM || s == SIGHUP) return {Wait::Kind::Interrupted, -1, {}, s};
    // SIGCHLD, the timeout or EINTR: look again.
  }
}

System::ShmClean PosixSystem::shm_clean() {
  const auto fastdds = in_path("fastdds");
  if (!fastdds) return {ShmClean::Result::Missing, "no fastdds in PATH"};
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0)
    return {ShmClean::Result::Failed, std::string("pipe: ") + std::strerror(errno)};
  const std::string exe = fastdds->string();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipefd[0]);
    ::close(pipefd[1]);
    return {ShmClean::Result::Failed, std::string("fork: ") + std::strerror(errno)};
  }
  if (pid == 0) {
    ::sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
    ::dup2(pipefd[1], 1);
    ::dup2(pipefd[1], 2);
    ::execl(exe.c_str(), exe.c_str(), "shm", "clean", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(pipefd[1]);
  std::string output;
  const double deadline = now() + 10.0;
  for (;;) {
    const double left = deadline - now();
    if (left <= 0) break;
    pollfd pfd{pipefd[0], POLLIN, 0};
    if (::poll(&pfd, 1, static_cast<int>(left * 1000) + 1) <= 0) continue;
    char buf[512];
    const ssize_t n = ::read(pipefd[0], buf, sizeof buf);
    if (n <= 0) break;
    output.append(buf, static_cast<std::size_t>(n));
  }
  ::close(pipefd[0]);
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (now() >= deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return {ShmClean::Result::Failed, "fastdds shm clean took over 10 s; killed"};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto st = from_wait_status(status);
  if (!st.success()) {
    while (!output.empty() && output.back() == '\n') output.pop_back();
    return {ShmClean::Result::Failed, st.describe() + (output.empty() ? "" : ": " + output)};
  }
  // Its report: "N zombie ports cleaned", "N zombie segments cleaned".
  std::istringstream lines(output);
  std::string line, text;
  while (std::getline(lines, line))
    if (line.find("cleaned") != std::string::npos) text += (text.empty() ? "" : ", ") + line;
  return {ShmClean::Result::Cleaned, text.empty() ? "done" : text};
}

std::optional<DomainLock> DomainLock::acquire(const std::filesystem::path& dir, int first,
                                              int last) {
  for (int d = first; d <= last; ++d) {
    const auto path = dir / ("dmu-session-domain-" + std::to_string(d) + ".lock");
    int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);  // another user's file
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return DomainLock(fd, d);
    ::close(fd);
  }
  return std::nullopt;
}

DomainLock::~DomainLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace dmu::launch
