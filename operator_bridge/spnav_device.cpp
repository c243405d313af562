#include "spnav_device.hpp"

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spnav.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

namespace dmu {
namespace {

// The one device that holds libspnav's process-wide connection.
std::atomic<const SpnavDevice*> g_owner{nullptr};

// spacenavd sends every event and response as 8 native int32 (libspnav's struct reqresp).
constexpr std::size_t kFrame = 8 * sizeof(std::int32_t);
// Bounds one poll() call when the daemon floods us, so that the caller's loop keeps running.
constexpr int kMaxFramesPerPoll = 1024;

// From libspnav's proto.h (not installed): a request and its response carry REQ_TAG | request;
// strings come back in 24-byte chunks (data[0..5]), data[6] holding the bytes remaining (bit 16
// set on continuation chunks) or a negative status.
constexpr std::int32_t kReqTag = 0x7faa0000;
constexpr std::int32_t kReqDevName = 0x2000;
constexpr int kStrChunk = 24;
constexpr std::int32_t kStrContBit = 0x10000;
// How long an added device's name may take before the news goes out without it.
constexpr auto kNameTimeout = std::chrono::seconds(1);

// libspnav writes to the socket with write(2): a daemon that dies during the handshake would
// kill the process with SIGPIPE. Blocks SIGPIPE in this thread for the handshake and swallows
// one raised meanwhile, without touching the process's signal dispositions.
class SigpipeBlock {
 public:
  SigpipeBlock() {
    sigemptyset(&pipe_);
    sigaddset(&pipe_, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    was_pending_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipe_, &old_);
  }
  ~SigpipeBlock() {
    if (!was_pending_) {
      sigset_t pending;
      sigpending(&pending);
      if (sigismember(&pending, SIGPIPE) == 1) {
        const timespec zero{};
        sigtimedwait(&pipe_, nullptr, &zero);
      }
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SigpipeBlock(const SigpipeBlock&) = delete;
  SigpipeBlock& operator=(const SigpipeBlock&) = delete;

 private:
  sigset_t pipe_{};
  sigset_t old_{};
  bool was_pending_ = false;
};

std::string env_socket() {
  const char* s = std::getenv("SPNAV_SOCKET");
  return s ? std::string(s) : std::string();
}

// "socket = PATH" of /etc/spnavrc, which libspnav tries between $SPNAV_SOCKET and the default.
std::string spnavrc_socket() {
  std::ifstream in("/etc/spnavrc");
  std::string line;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    if (line.compare(first, 6, "socket") != 0) continue;
    const auto eq = line.find('=', first);
    if (eq == std::string::npos) continue;
    const auto b = line.find_first_not_of(" \t\r", eq + 1);
    if (b == std::string::npos) continue;
    const auto e = line.find_last_not_of(" \t\r");
    return line.substr(b, e - b + 1);
  }
  return {};
}

// Why nobody answers at `path`, for the message only (the connection itself is libspnav's).
std::string diagnose(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return errno == ENOENT ? "no such file" : std::string(std::strerror(errno));
  if (!S_ISSOCK(st.st_mode)) return "not a socket";
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path) return "path too long for a UNIX socket";
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size());
  const int s = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s < 0) return std::strerror(errno);
  const int r = ::connect(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
  const int err = errno;
  ::close(s);
  if (r == 0) return "a daemon answers now; it was not there a moment ago";
  if (err == ECONNREFUSED) return "nothing listens there: a stale socket of a stopped daemon?";
  if (err == EACCES) return "permission denied";
  return std::strerror(err);
}

// The path the daemon bound, as the kernel reports it for our end of the connection.
std::string peer_path(int fd) {
  sockaddr_un addr{};
  socklen_t len = sizeof addr;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return {};
  const auto offset = offsetof(sockaddr_un, sun_path);
  if (len <= offset || addr.sun_path[0] == '\0') return {};
  return std::string(addr.sun_path, strnlen(addr.sun_path, len - offset));
}

bool same_socket(const std::string& a, const std::string& b) {
  std::error_code ec;
  return a == b || std::filesystem::equivalent(a, b, ec);
}

}  // namespace

std::string SpnavDevice::configured_socket() {
  std::string env = env_socket();
  return env.empty() ? std::string(kDefaultSocket) : env;
}

SpnavDevice::~SpnavDevice() {
  close();
}

bool SpnavDevice::open(std::string& why) {
  close();
  const SpnavDevice* expected = nullptr;
  if (!g_owner.compare_exchange_strong(expected, this)) {
    why =
        "another SpnavDevice of this process is open: libspnav keeps a single connection per "
        "process; close that device first";
    return false;
  }
  if (spnav_fd() != -1) {
    g_owner.store(nullptr);
    why =
        "libspnav is already connected by other code of this process (spnav_open outside "
        "SpnavDevice); it allows one connection per process";
    return false;
  }

  const std::string env = env_socket();
  const std::string rc = spnavrc_socket();
  // libspnav 1.0 leaks its event queue head (48 bytes) on every failed spnav_open; a bridge
  // retrying each second would leak 4 MB a day. Without a socket file at any of the paths it
  // tries, the open cannot succeed, so it is not attempted.
  const auto is_socket = [](const std::string& path) {
    struct stat st {};
    return !path.empty() && ::stat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode);
  };
  SigpipeBlock no_sigpipe;
  if ((!is_socket(env) && !is_socket(rc) && !is_socket(kDefaultSocket)) || spnav_open() == -1) {
    g_owner.store(nullptr);
    if (!env.empty()) {
      why = "no spacenavd at " + env + " (from SPNAV_SOCKET; " + diagnose(env) +
            "): start spacenavd with that socket, or unset SPNAV_SOCKET to use " + kDefaultSocket;
    } else {
      std::string tried;
      if (!rc.empty() && rc != kDefaultSocket)
        tried = rc + " (from /etc/spnavrc; " + diagnose(rc) + ") nor at ";
      why = "no spacenavd at " + tried + kDefaultSocket + " (" + diagnose(kDefaultSocket) +
            "): start spacenavd, or set SPNAV_SOCKET to the socket of a running one";
    }
    return false;
  }

  fd_ = spnav_fd();
  socket_path_ = peer_path(fd_);
  if (!env.empty() && !socket_path_.empty() && !same_socket(env, socket_path_)) {
    const std::string reached = socket_path_;
    spnav_close();
    fd_ = -1;
    socket_path_.clear();
    g_owner.store(nullptr);
    why = "no spacenavd at " + env + " (from SPNAV_SOCKET; " + diagnose(env) +
          "); libspnav fell back to the daemon at " + reached +
          ", which is not used: start spacenavd at " + env + ", or unset SPNAV_SOCKET";
    return false;
  }

  protocol_ = spnav_protocol();
  if (protocol_ >= 1) {
    // Input, and device events: a SpaceMouse unplugged while deflected sends no motion, only
    // its removal tells us to zero the input. (spacenavd's default for protocol 1 anyway.)
    spnav_evmask(SPNAV_EVMASK_INPUT | SPNAV_EVMASK_DEV);
    std::array<char, 256> name{};
    if (spnav_dev_name(name.data(), static_cast<int>(name.size())) >= 0) device_name_ = name.data();
    // Last: spacenavd sends no reply to it, and the tests' fake daemon takes it for the end of
    // the handshake. Only with protocol 1: a protocol-0 daemon would take its 32 bytes for
    // eight sensitivity values and scale the motion by them.
    spnav_client_name("dmu-operator");
  }
  open_ = true;
  lost_ = false;
  error_.clear();
  news_.clear();
  name_requests_ = 0;
  name_wanted_ = false;
  name_expect_ = -1;
  return true;
}

std::optional<std::string> SpnavDevice::take_device_news() {
  if (news_.empty()) return std::nullopt;
  std::string news = std::move(news_.front());
  news_.pop_front();
  return news;
}

void SpnavDevice::add_news(std::string news) {
  constexpr std::size_t kMaxNews = 16;  // a caller that never takes them holds no more
  news_.push_back(std::move(news));
  if (news_.size() > kMaxNews) news_.pop_front();
}

bool SpnavDevice::fail_lost(const std::string& why) {
  lost_ = true;
  error_ = why;
  return false;
}

bool SpnavDevice::poll(std::vector<InputEvent>& out, std::chrono::milliseconds timeout) {
  using Clock = std::chrono::steady_clock;
  if (!open_) {
    error_ = "the SpaceMouse is not open";
    return false;
  }
  if (lost_) return false;

  const auto deadline = Clock::now() + std::max(timeout, std::chrono::milliseconds(0));
  for (;;) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::max<std::int64_t>(left.count(), 0)));
    if (r > 0) break;
    if (r < 0 && errno != EINTR)
      return fail_lost(std::string("waiting for spacenavd: ") + std::strerror(errno));
    if (r == 0 || Clock::now() >= deadline) {
      check_name_deadline();
      return true;
    }
  }
  if (!read_pending(out)) return false;
  check_name_deadline();
  return true;
}

bool SpnavDevice::read_pending(std::vector<InputEvent>& out) {
  using Clock = std::chrono::steady_clock;
  // spnav_poll_event cannot tell "no event" from "daemon gone" (both give 0), and it reads a
  // frame with a single read(2), so a frame is only handed to it once all of it is here. It
  // keeps no bytes of its own between calls (only spnav_remove_events queues events, and we
  // never call it), so peeking at the socket shows exactly what it will read.
  for (int n = 0; n < kMaxFramesPerPoll; ++n) {
    std::array<char, kFrame> buf{};
    ssize_t got = ::recv(fd_, buf.data(), buf.size(), MSG_PEEK | MSG_DONTWAIT);
    if (got < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
      return fail_lost(std::string("reading from spacenavd: ") + std::strerror(errno));
    }
    if (got == 0) return fail_lost("spacenavd closed the connection");
    if (static_cast<std::size_t>(got) < kFrame) {
      // The rest of a frame the daemon is writing; peeked bytes keep the socket readable, so
      // poll(2) cannot wait for them.
      const auto give_up = Clock::now() + std::chrono::seconds(1);
      while (got > 0 && static_cast<std::size_t>(got) < kFrame) {
        if (Clock::now() >= give_up) return fail_lost("spacenavd sent a truncated event");
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        got = ::recv(fd_, buf.data(), buf.size(), MSG_PEEK | MSG_DONTWAIT);
        if (got < 0 && (errno == EAGAIN || errno == EINTR)) got = 1;
      }
      if (got <= 0) return fail_lost("spacenavd closed the connection in the middle of an event");
    }

    std::array<std::int32_t, 8> frame{};
    std::memcpy(frame.data(), buf.data(), kFrame);
    if (name_requests_ > 0 && frame[0] == (kReqTag | kReqDevName)) {
      // The answer to our name request: ours to read (libspnav would drop it as a stray).
      got = ::recv(fd_, buf.data(), buf.size(), MSG_DONTWAIT);
      if (got != static_cast<ssize_t>(kFrame))
        return fail_lost("spacenavd's answer vanished from the socket while being read");
      take_name_chunk(frame);
      continue;
    }

    spnav_event ev{};
    switch (spnav_poll_event(&ev)) {
      case SPNAV_EVENT_MOTION: {
        InputEvent e;
        e.kind = InputKind::Motion;
        e.axes = {double(ev.motion.x),  double(ev.motion.y),  double(ev.motion.z),
                  double(ev.motion.rx), double(ev.motion.ry), double(ev.motion.rz)};
        out.push_back(e);
        break;
      }
      case SPNAV_EVENT_BUTTON: {
        InputEvent e;
        e.kind = ev.button.press ? InputKind::Press : InputKind::Release;
        e.button = ev.button.bnum;
        out.push_back(e);
        break;
      }
      case SPNAV_EVENT_DEV:
        if (ev.dev.op == SPNAV_DEV_RM) {
          // spacenavd drops the removed device's pending motion and sends nothing else: the
          // last deflection would be held.
          out.push_back(InputEvent{});
          device_name_.clear();
          name_wanted_ = false;
          add_news("SpaceMouse removed: input zeroed");
        } else if (ev.dev.op == SPNAV_DEV_ADD) {
          if (!request_name()) return false;
        }
        break;
      default:  // configuration events, stray responses: not input
        break;
    }
  }
  return true;
}

// spnav_dev_name() would do, but libspnav's requests first discard whatever is pending on the
// socket and take the next frame for the answer: events around a hot-plug would be lost, a
// cap released meanwhile among them. So the request is sent here and its answer picked out of
// the stream by read_pending().
bool SpnavDevice::request_name() {
  std::array<std::int32_t, 8> req{};
  req[0] = kReqTag | kReqDevName;
  const char* p = reinterpret_cast<const char*>(req.data());
  std::size_t left = kFrame;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (left > 0) {
    const ssize_t n = ::send(fd_, p, left, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      p += n;
      left -= static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) &&
        std::chrono::steady_clock::now() < give_up) {
      pollfd w{fd_, POLLOUT, 0};
      ::poll(&w, 1, 100);
      continue;
    }
    return fail_lost(std::string("asking spacenavd for the added device's name: ") +
                     (n < 0 ? std::strerror(errno) : "nothing written"));
  }
  ++name_requests_;
  name_wanted_ = true;
  name_deadline_ = std::chrono::steady_clock::now() + kNameTimeout;
  return true;
}

void SpnavDevice::take_name_chunk(const std::array<std::int32_t, 8>& frame) {
  const std::int32_t status = frame[7];
  bool failed = status < 0;
  if (!failed) {
    const int left = status & 0xffff;
    if ((status & kStrContBit) == 0) {
      name_in_.clear();
      name_expect_ = left;
    } else if (name_expect_ < 0 || left != name_expect_) {
      failed = true;
    }
    if (!failed) {
      const int n = std::min(left, kStrChunk);
      name_in_.append(reinterpret_cast<const char*>(frame.data() + 1), static_cast<std::size_t>(n));
      name_expect_ -= n;
      if (name_expect_ > 0) return;  // more chunks to come
    }
  }
  name_expect_ = -1;
  --name_requests_;
  if (name_requests_ > 0 || !name_wanted_) return;  // an earlier request's, or cancelled
  name_wanted_ = false;
  device_name_ = failed ? std::string() : name_in_.substr(0, name_in_.find('\0'));
  add_news("SpaceMouse added: " + (device_name_.empty() ? std::string("a device") : device_name_));
}

void SpnavDevice::check_name_deadline() {
  if (!name_wanted_ || std::chrono::steady_clock::now() < name_deadline_) return;
  name_wanted_ = false;  // a late answer is still read, and ignored
  add_news("SpaceMouse added: a device");
}

void SpnavDevice::close() {
  if (!open_) return;
  spnav_close();
  open_ = false;
  lost_ = false;
  fd_ = -1;
  protocol_ = -1;
  device_name_.clear();
  socket_path_.clear();
  news_.clear();
  name_requests_ = 0;
  name_wanted_ = false;
  name_expect_ = -1;
  g_owner.store(nullptr);
}

}  // namespace dmu
