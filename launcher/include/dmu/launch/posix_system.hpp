#pragma once
// The real `System` of dmu-launch: fork/exec with each process's output in LOGDIR/NAME.log,
// signals to process groups, waits with sigtimedwait, `fastdds shm clean`; and the DDS domain
// lease that deploy/run-scenario.sh uses too.

#include <signal.h>

#include <filesystem>
#include <optional>
#include <utility>

#include "dmu/launch/supervisor.hpp"

namespace dmu::launch {

class PosixSystem : public System {
 public:
  // Blocks SIGCHLD, SIGINT, SIGTERM and SIGHUP for the launcher, so that wait() takes them as
  // they come instead of a handler racing the loop; children get the mask back.
  explicit PosixSystem(std::filesystem::path log_dir);
  ~PosixSystem() override;
  PosixSystem(const PosixSystem&) = delete;
  PosixSystem& operator=(const PosixSystem&) = delete;

  double now() override;
  Start start(const Command& command, const std::string& name, int run) override;
  void signal(int pid, int sig) override;
  Wait wait(double deadline) override;
  ShmClean shm_clean() override;

 private:
  std::filesystem::path log_dir_;
  sigset_t waited_;
  sigset_t old_mask_;
};

// One of the domains [first, last] that no other session on this host holds: an flock on
// DIR/dmu-session-domain-N.lock, held while this object lives (the same files as
// deploy/run-scenario.sh, so the two never pick the same domain).
class DomainLock {
 public:
  static std::optional<DomainLock> acquire(const std::filesystem::path& dir = "/tmp", int first = 1,
                                           int last = 19);
  DomainLock(DomainLock&& o) noexcept : fd_(o.fd_), domain_(o.domain_) { o.fd_ = -1; }
  DomainLock& operator=(DomainLock&& o) noexcept {
    std::swap(fd_, o.fd_);
    std::swap(domain_, o.domain_);
    return *this;
  }
  DomainLock(const DomainLock&) = delete;
  ~DomainLock();
  int domain() const { return domain_; }

 private:
  DomainLock(int fd, int domain) : fd_(fd), domain_(domain) {}
  int fd_ = -1;
  int domain_ = -1;
};

}  // namespace dmu::launch
