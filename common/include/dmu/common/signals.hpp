#pragma once
// Stopping a process cleanly on SIGINT (Ctrl-C) and SIGTERM (a launcher, a test, kill).

#include <atomic>

namespace dmu::common {

// Installs handlers for SIGINT and SIGTERM that set the returned flag, which the process's
// loop polls (Session::run, run_agent, the viewer, dmu-ctl's watch modes). The handlers are
// installed with SA_RESTART, as std::signal installs them on glibc, so that a read interrupted
// by the signal goes on and the loop sees the flag at its next poll. Every call installs them
// again and returns the same flag; the flag is never cleared.
const std::atomic<bool>& stop_on_signals();

// SIGPIPE ignored: a peer that goes away mid-write (a browser, spacenavd) is an error code of
// the write, not the end of the process.
void ignore_broken_pipes();

}  // namespace dmu::common
