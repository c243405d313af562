#pragma once
// Supervision of a session's processes: start, restart with backoff by each one's policy,
// live status, a clean stop of everything. The operating system is behind `System`, so that
// tests drive the same logic with fake processes and a fake clock.

#include <iosfwd>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "dmu/launch/session.hpp"

namespace dmu::launch {

// "SIGKILL" for 9; "signal N" for what has no common name.
std::string signal_name(int sig);

struct ExitStatus {
  bool signaled = false;
  int value = 0;  // the exit code, or the signal that ended the process

  static ExitStatus exited(int code) { return {false, code}; }
  static ExitStatus killed(int sig) { return {true, sig}; }
  bool success() const { return !signaled && value == 0; }
  int code() const { return signaled ? 128 + value : value; }  // as a shell reports it
  std::string describe() const;  // "exited with 3", "killed by SIGKILL"
};

class System {
 public:
  struct Start {
    int pid = -1;       // > 0 when started
    std::string error;  // why not
  };
  struct Wait {
    enum class Kind { Timeout, Exited, Interrupted };
    Kind kind = Kind::Timeout;
    int pid = -1;       // Exited
    ExitStatus status;  // Exited
    int signal = 0;     // Interrupted: SIGINT, SIGTERM, ...
  };
  struct ShmClean {
    enum class Result { Cleaned, Missing, Failed };
    Result result = Result::Cleaned;
    std::string text;  // what was cleaned, or why it failed
  };

  virtual ~System() = default;
  virtual double now() = 0;  // seconds, monotonic
  // `run` counts the process's starts from 1 (for its log).
  virtual Start start(const Command& command, const std::string& name, int run) = 0;
  virtual void signal(int pid, int sig) = 0;  // the process and what it started
  // Until a child exits, the launcher is interrupted, or now() reaches `deadline`.
  virtual Wait wait(double deadline) = 0;
  virtual ShmClean shm_clean() = 0;  // `fastdds shm clean`
};

struct SupervisorOptions {
  double status_interval = 5.0;  // s; the table at most this often (0: at every change)
  double stop_timeout = 5.0;     // s from SIGTERM to SIGKILL
  double backoff_reset = 10.0;   // s; a process that ran this long restarts after MIN again
  double kill_wait = 5.0;        // s after SIGKILL before giving up on a process
};

enum class State { Running, Backoff, Stopped, Failed };
std::string_view to_string(State s);

struct ProcessStatus {
  std::string name;
  std::string host;
  State state = State::Stopped;
  int pid = -1;
  int runs = 0;      // starts so far
  int restarts = 0;  // starts after the first
  double started_at = 0.0;
  double next_start = 0.0;  // in backoff
  double delay = 0.0;       // the next backoff delay
  std::optional<ExitStatus> last_exit;
  bool terminated = false;  // sent SIGTERM by the stop
  bool killed = false;      // sent SIGKILL after the stop timeout
};

class Supervisor {
 public:
  // `commands`: one per process of `session`, in its order (plan_session).
  Supervisor(const Session& session, std::vector<Command> commands, System& system,
             std::ostream& out, SupervisorOptions options = {});

  // Runs the session to its end. Returns stop_when's exit code (128 + signal if one ended
  // it), 130 if the launcher was interrupted.
  int run();

  const std::vector<ProcessStatus>& processes() const { return procs_; }
  int shm_cleans() const { return shm_cleans_; }

 private:
  void start(std::size_t i);
  void on_exit(std::size_t i, ExitStatus status);
  void begin_stop(int code, const std::string& why);
  void clean_shm(const std::string& why);
  void print_status();
  void print_summary();
  std::ostream& event();  // a line's time stamp
  void changed() { dirty_ = true; }
  std::string uptime(const ProcessStatus& p) const;

  const Session& session_;
  std::vector<Command> commands_;
  System& sys_;
  std::ostream& out_;
  SupervisorOptions opt_;
  std::vector<ProcessStatus> procs_;
  std::size_t stop_index_ = 0;
  double t0_ = 0.0;
  bool dirty_ = false;
  double last_status_ = -std::numeric_limits<double>::infinity();
  bool stopping_ = false;
  std::string stop_reason_;
  double kill_at_ = 0.0;
  bool kill_sent_ = false;
  double give_up_at_ = 0.0;
  int exit_code_ = 0;
  int shm_cleans_ = 0;
  bool shm_missing_told_ = false;
};

}  // namespace dmu::launch
