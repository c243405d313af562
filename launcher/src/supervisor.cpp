#include "dmu/launch/supervisor.hpp"

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <ostream>
#include <sstream>

namespace dmu::launch {

std::string signal_name(int sig) {
  switch (sig) {
    case SIGHUP:
      return "SIGHUP";
    case SIGINT:
      return "SIGINT";
    case SIGQUIT:
      return "SIGQUIT";
    case SIGILL:
      return "SIGILL";
    case SIGTRAP:
      return "SIGTRAP";
    case SIGABRT:
      return "SIGABRT";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGKILL:
      return "SIGKILL";
    case SIGUSR1:
      return "SIGUSR1";
    case SIGSEGV:
      return "SIGSEGV";
    case SIGUSR2:
      return "SIGUSR2";
    case SIGPIPE:
      return "SIGPIPE";
    case SIGALRM:
      return "SIGALRM";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "signal " + std::to_string(sig);
  }
}

std::string ExitStatus::describe() const {
  return signaled ? "killed by " + signal_name(value) : "exited with " + std::to_string(value);
}

std::string_view to_string(State s) {
  switch (s) {
    case State::Running:
      return "running";
    case State::Backoff:
      return "backoff";
    case State::Stopped:
      return "stopped";
    case State::Failed:
      return "failed";
  }
  return "stopped";
}

namespace {

std::string seconds(double s) {
  std::ostringstream os;
  os << s << " s";
  return os.str();
}

std::string pad(const std::string& s, std::size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size() + 1, ' ');
}

}  // namespace

Supervisor::Supervisor(const Session& session, std::vector<Command> commands, System& system,
                       std::ostream& out, SupervisorOptions options)
    : session_(session), commands_(std::move(commands)), sys_(system), out_(out), opt_(options) {
  for (std::size_t i = 0; i < session_.processes.size(); ++i) {
    const auto& spec = session_.processes[i];
    ProcessStatus p;
    p.name = spec.name;
    p.host = spec.host;
    p.delay = spec.restart.backoff_initial;
    procs_.push_back(p);
    if (spec.name == session_.stop_when) stop_index_ = i;
  }
}

std::ostream& Supervisor::event() {
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "[%8.2f] ", sys_.now() - t0_);
  return out_ << stamp;
}

std::string Supervisor::uptime(const ProcessStatus& p) const {
  if (p.state != State::Running) return "-";
  const double s = sys_.now() - p.started_at;
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  else
    std::snprintf(buf, sizeof buf, "%d:%02d:%02d", int(s) / 3600, int(s) / 60 % 60, int(s) % 60);
  return buf;
}

void Supervisor::start(std::size_t i) {
  auto& p = procs_[i];
  const bool restart = p.runs > 0;
  ++p.runs;
  if (restart) ++p.restarts;
  const auto started = sys_.start(commands_[i], p.name, p.runs);
  changed();
  if (started.pid <= 0) {
    event() << p.name << " cannot start: " << started.error << "\n";
    // As a shell reports a program it cannot run; the restart policy decides what follows.
    p.started_at = sys_.now();
    on_exit(i, ExitStatus::exited(127));
    return;
  }
  p.pid = started.pid;
  p.state = State::Running;
  p.started_at = sys_.now();
  event() << p.name << " (pid " << p.pid << ") started on " << p.host;
  if (restart) out_ << " (restart " << p.restarts << ")";
  out_ << "\n" << std::flush;
}

void Supervisor::on_exit(std::size_t i, ExitStatus status) {
  auto& p = procs_[i];
  const auto& spec = session_.processes[i];
  const double ran = sys_.now() - p.started_at;
  const int pid = p.pid;
  p.pid = -1;
  p.last_exit = status;
  changed();
  std::ostream& os = event();
  os << p.name;
  if (pid > 0) os << " (pid " << pid << ")";
  os << " " << status.describe();
  if (stopping_) {
    p.state = State::Stopped;
    os << (p.killed       ? " (after the stop timeout)"
           : p.terminated ? " (stopped)"
                          : "")
       << "\n"
       << std::flush;
    return;
  }
  const auto policy = spec.restart.policy;
  const bool wants =
      policy == RestartPolicy::Always || (policy == RestartPolicy::OnFailure && !status.success());
  if (wants && spec.restart.max_restarts && p.restarts >= int(*spec.restart.max_restarts)) {
    p.state = status.success() ? State::Stopped : State::Failed;
    os << "; max_restarts " << *spec.restart.max_restarts << " reached: it stays down\n";
  } else if (wants) {
    // A run long enough counts as healthy: the next failure starts the sequence anew.
    if (ran >= opt_.backoff_reset) p.delay = spec.restart.backoff_initial;
    const double delay = p.delay;
    p.delay = std::min(2.0 * p.delay, spec.restart.backoff_max);
    p.next_start = sys_.now() + delay;
    p.state = State::Backoff;
    os << "; restart " << p.restarts + 1 << " in " << seconds(delay) << "\n";
  } else if (status.success()) {
    p.state = State::Stopped;
    os << "\n";
  } else {
    p.state = State::Failed;
    os << "; restart " << to_string(policy) << ": it stays down\n";
  }
  os << std::flush;
  // Fast DDS leaves the shared-memory segments of a killed process behind; clean them before
  // anything restarts.
  if (status.signaled) clean_shm("after " + p.name + "'s " + signal_name(status.value));
  if (i == stop_index_ && p.state != State::Backoff)
    begin_stop(status.code(), "stop_when " + p.name + " " + status.describe());
}

void Supervisor::begin_stop(int code, const std::string& why) {
  stopping_ = true;
  exit_code_ = code;
  stop_reason_ = why;
  int running = 0;
  for (auto& p : procs_) {
    if (p.state == State::Running) {
      sys_.signal(p.pid, SIGTERM);
      p.terminated = true;
      ++running;
    } else if (p.state == State::Backoff) {
      p.state = State::Stopped;  // its restart is cancelled
    }
  }
  changed();
  event() << "stopping (" << why << "): ";
  if (running == 0)
    out_ << "nothing is left running\n";
  else
    out_ << "SIGTERM to " << running << " process" << (running == 1 ? "" : "es")
         << ", SIGKILL to what is left after " << seconds(opt_.stop_timeout) << "\n";
  out_ << std::flush;
  kill_at_ = sys_.now() + opt_.stop_timeout;
}

void Supervisor::clean_shm(const std::string& why) {
  if (shm_missing_told_) return;
  ++shm_cleans_;
  const auto r = sys_.shm_clean();
  switch (r.result) {
    case System::ShmClean::Result::Cleaned:
      event() << "fastdds shm clean (" << why << "): " << r.text << "\n";
      break;
    case System::ShmClean::Result::Missing:
      shm_missing_told_ = true;
      event() << "fastdds not found: " << r.text
              << "; shared-memory leftovers of killed processes stay in /dev/shm\n";
      break;
    case System::ShmClean::Result::Failed:
      event() << "fastdds shm clean (" << why << ") failed: " << r.text << "\n";
      break;
  }
  out_ << std::flush;
}

void Supervisor::print_status() {
  std::size_t wn = 4, wh = 4;
  for (const auto& p : procs_) {
    wn = std::max(wn, p.name.size());
    wh = std::max(wh, p.host.size());
  }
  event() << "status\n";
  out_ << "  " << pad("NAME", wn) << pad("HOST", wh) << pad("PID", 8) << pad("STATE", 8)
       << pad("RESTARTS", 8) << "UPTIME\n";
  for (const auto& p : procs_) {
    std::string state(to_string(p.state));
    if (p.state == State::Backoff) {
      char buf[32];
      std::snprintf(buf, sizeof buf, " (%.1f s)", std::max(0.0, p.next_start - sys_.now()));
      state += buf;
    }
    out_ << "  " << pad(p.name, wn) << pad(p.host, wh)
         << pad(p.pid > 0 ? std::to_string(p.pid) : "-", 8) << pad(state, 8)
         << pad(std::to_string(p.restarts), 8) << uptime(p) << "\n";
  }
  out_ << std::flush;
  dirty_ = false;
  last_status_ = sys_.now();
}

void Supervisor::print_summary() {
  std::size_t wn = 4, wh = 4;
  for (const auto& p : procs_) {
    wn = std::max(wn, p.name.size());
    wh = std::max(wh, p.host.size());
  }
  event() << "session " << session_.name << " ended (" << stop_reason_ << "): exit code "
          << exit_code_ << "\n";
  out_ << "  " << pad("NAME", wn) << pad("HOST", wh) << pad("RESTARTS", 8) << "EXIT\n";
  for (const auto& p : procs_) {
    std::string exit = p.last_exit ? p.last_exit->describe() : "never ran";
    if (p.killed)
      exit += " after the " + seconds(opt_.stop_timeout) + " stop timeout";
    else if (p.terminated)
      exit += " after SIGTERM";
    if (p.state == State::Running) exit = "did not die (pid " + std::to_string(p.pid) + ")";
    out_ << "  " << pad(p.name, wn) << pad(p.host, wh) << pad(std::to_string(p.restarts), 8) << exit
         << "\n";
  }
  out_ << std::flush;
}

int Supervisor::run() {
  t0_ = sys_.now();
  for (std::size_t i = 0; i < procs_.size() && !stopping_; ++i) start(i);
  if (!stopping_) print_status();
  for (;;) {
    double now = sys_.now();
    const bool any_running = std::any_of(procs_.begin(), procs_.end(),
                                         [](const auto& p) { return p.state == State::Running; });
    if (stopping_) {
      if (!any_running) break;
      if (!kill_sent_ && now >= kill_at_) {
        int left = 0;
        for (auto& p : procs_)
          if (p.state == State::Running) {
            sys_.signal(p.pid, SIGKILL);
            p.killed = true;
            ++left;
          }
        kill_sent_ = true;
        give_up_at_ = now + opt_.kill_wait;
        event() << "SIGKILL to " << left << " process" << (left == 1 ? "" : "es")
                << " still running\n"
                << std::flush;
      } else if (kill_sent_ && now >= give_up_at_) {
        event() << "giving up on processes that outlived SIGKILL by " << seconds(opt_.kill_wait)
                << "\n";
        exit_code_ = 1;
        break;
      }
    } else {
      for (std::size_t i = 0; i < procs_.size() && !stopping_; ++i)
        if (procs_[i].state == State::Backoff && procs_[i].next_start <= now) start(i);
    }
    now = sys_.now();
    if (dirty_ && !stopping_ && now >= last_status_ + opt_.status_interval) print_status();

    double deadline = std::numeric_limits<double>::infinity();
    if (stopping_) {
      deadline = kill_sent_ ? give_up_at_ : kill_at_;
    } else {
      for (const auto& p : procs_)
        if (p.state == State::Backoff) deadline = std::min(deadline, p.next_start);
      if (dirty_) deadline = std::min(deadline, last_status_ + opt_.status_interval);
    }
    const auto w = sys_.wait(deadline);
    if (w.kind == System::Wait::Kind::Exited) {
      for (std::size_t i = 0; i < procs_.size(); ++i)
        if (procs_[i].pid == w.pid && procs_[i].state == State::Running) {
          on_exit(i, w.status);
          break;
        }
    } else if (w.kind == System::Wait::Kind::Interrupted) {
      if (!stopping_) {
        begin_stop(130, signal_name(w.signal) + " to dmu-launch");
      } else if (!kill_sent_) {
        event() << signal_name(w.signal) << " again: not waiting for the stop timeout\n";
        kill_at_ = sys_.now();
      }
    }
  }
  clean_shm("at the end of the session");
  print_summary();
  return exit_code_;
}

}  // namespace dmu::launch
