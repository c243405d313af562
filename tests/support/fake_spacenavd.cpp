// dmu-fake-spacenavd: a stand-in for spacenavd on its UNIX socket, for tests without a
// SpaceMouse. It speaks the daemon's socket protocol as spacenavd 1.x does, so that the real
// libspnav is exercised end to end, and plays a script of motion, button and device (hot-plug)
// events to every client. Written from the protocol (libspnav's proto.h and what spacenavd
// answers), not from spacenavd's code.
//
// The protocol, native byte order:
// - A client starts in protocol 0. There it may send 4-byte floats, its sensitivity; the
//   int REQ_TAG | REQ_CHANGE_PROTO | version (a NaN as a float) asks for another protocol,
//   answered by the same 4-byte int carrying min(version, 1), after which the client is in
//   that protocol. libspnav >= 1.0 sends it first thing and takes 300 ms without an answer
//   for a daemon older than 1.0, to which it then sends the sensitivity 1.0.
// - Protocol 1: requests and responses are 32-byte frames {type, data[7]}; a response repeats
//   the request's type and carries its status in data[6] (negative: failure). Strings travel
//   in 24-byte chunks (data[0..5]); data[6] holds the bytes remaining, with bit 16 set on
//   continuation chunks. The client name (REQ_SET_NAME) and the serial device path get no
//   response.
// - Events, in both protocols: 32-byte frames {UEV_MOTION, x, y, z, rx, ry, rz, period ms},
//   {UEV_PRESS or UEV_RELEASE, button, 0...}, filtered by the client's event mask (protocol 0:
//   motion and buttons; protocol 1 starts with motion, buttons and device events).
// - Device events (hot-plug), to clients whose mask has them, i.e. protocol 1 only:
//   {UEV_DEV, op (0 added, 1 removed), device id, device type, USB vendor, USB product, 0, 0}.
//   As in spacenavd, a removal sends no motion: a client holding the last deflection must zero
//   it itself. Without a device, the device queries fail (status -1).
//
// A client is "ready" (wait-client) once its handshake is over: when its name has arrived
// (libspnav clients set it last), when it sent a sensitivity in protocol 0, or when it has
// said nothing for --grace-ms (clients of libspnav < 1.0 send nothing at all).

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

// ---- protocol constants (libspnav's proto.h) ----
constexpr std::int32_t kReqTag = 0x7faa0000;
constexpr std::int32_t kReqChangeProto = 0x5500;
constexpr int kMaxProto = 1;

enum : std::int32_t { kUevMotion = 0, kUevPress = 1, kUevRelease = 2, kUevDev = 3 };
enum : std::int32_t { kDevAdd = 0, kDevRm = 1 };  // SPNAV_DEV_ADD, SPNAV_DEV_RM
enum : unsigned { kMaskMotion = 1, kMaskButton = 2, kMaskDev = 4 };

// clang-format off
enum : std::int32_t {
  kSetName = 0x1000, kSetSens, kGetSens, kSetEvmask, kGetEvmask,
  kDevName = 0x2000, kDevPath, kDevNaxes, kDevNbuttons, kDevUsbid, kDevType,
  kScfgSens = 0x3000, kGcfgSens, kScfgSensAxis, kGcfgSensAxis, kScfgDeadzone, kGcfgDeadzone,
  kScfgInvert, kGcfgInvert, kScfgAxismap, kGcfgAxismap, kScfgBnmap, kGcfgBnmap,
  kScfgBnaction, kGcfgBnaction, kScfgKbmap, kGcfgKbmap, kScfgSwapyz, kGcfgSwapyz,
  kScfgLed, kGcfgLed, kScfgGrab, kGcfgGrab, kScfgSerdev, kGcfgSerdev, kScfgRepeat, kGcfgRepeat,
  kCfgSave = 0x3ffe, kCfgRestore, kCfgReset,
};
// clang-format on

constexpr int kChunk = 24;
constexpr std::int32_t kContBit = 0x10000;
constexpr int kMaxAxes = 64;  // spacenavd's limits for per-axis and per-button settings
constexpr int kMaxButtons = 64;
constexpr int kBnActions = 6;                          // SPNAV_MAX_BNACT
constexpr std::int32_t kDevSpaceMouseCompact = 0x20f;  // SPNAV_DEV_SMCOMP
constexpr std::int32_t kUsbVendor = 0x256f;            // 3Dconnexion
constexpr std::int32_t kUsbProduct = 0xc635;           // SpaceMouse Compact

struct Frame {
  std::int32_t type = 0;
  std::array<std::int32_t, 7> data{};
};
static_assert(sizeof(Frame) == 32);

// ---- the script ----
struct Command {
  enum Kind {
    Motion,
    Press,
    Release,
    DeviceRemove,
    DeviceAdd,
    Sleep,
    WaitClient,
    Close,
    Exit
  } kind = Motion;
  std::array<std::int32_t, 6> axes{};
  long value = 0;    // button, milliseconds or client count
  std::string name;  // device-add: the new device's name; empty: the previous one
  int line = 0;
};

class ScriptError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

bool parse_long(const std::string& s, long min, long max, long& out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && out >= min && out <= max;
}

// Nothing for a blank or comment line.
std::optional<Command> parse_command(const std::string& raw, const std::string& source, int no) {
  const std::string text = raw.substr(0, raw.find('#'));
  std::istringstream in(text);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  if (w.empty()) return std::nullopt;
  const auto fail = [&](const std::string& what) -> ScriptError {
    return ScriptError(source + ":" + std::to_string(no) + ": " + what + " (in \"" + raw + "\")");
  };
  const auto args = [&](std::size_t n, const char* usage) {
    if (w.size() != n + 1) throw fail(std::string("expected \"") + usage + "\"");
  };
  Command c;
  c.line = no;
  constexpr long i32min = std::numeric_limits<std::int32_t>::min();
  constexpr long i32max = std::numeric_limits<std::int32_t>::max();
  if (w[0] == "motion") {
    args(6, "motion TX TY TZ RX RY RZ");
    c.kind = Command::Motion;
    for (int i = 0; i < 6; ++i) {
      long v = 0;
      if (!parse_long(w[i + 1], i32min, i32max, v))
        throw fail("motion values are 32-bit integers, as spacenavd sends them; got \"" + w[i + 1] +
                   "\"");
      c.axes[i] = static_cast<std::int32_t>(v);
    }
  } else if (w[0] == "press" || w[0] == "release") {
    args(1, (w[0] + " N").c_str());
    c.kind = w[0] == "press" ? Command::Press : Command::Release;
    if (!parse_long(w[1], 0, i32max, c.value))
      throw fail("the button is a number >= 0; got \"" + w[1] + "\"");
  } else if (w[0] == "device-remove") {
    args(0, "device-remove");
    c.kind = Command::DeviceRemove;
  } else if (w[0] == "device-add") {
    c.kind = Command::DeviceAdd;
    const auto b = text.find_first_not_of(" \t", text.find("device-add") + 10);
    if (b != std::string::npos) c.name = text.substr(b, text.find_last_not_of(" \t") - b + 1);
  } else if (w[0] == "sleep") {
    args(1, "sleep MS");
    c.kind = Command::Sleep;
    if (!parse_long(w[1], 0, 3'600'000, c.value))
      throw fail("sleep takes milliseconds, 0 to 3600000; got \"" + w[1] + "\"");
  } else if (w[0] == "wait-client") {
    if (w.size() > 2) throw fail("expected \"wait-client [N]\"");
    c.kind = Command::WaitClient;
    c.value = 1;
    if (w.size() == 2 && !parse_long(w[1], 1, 1000, c.value))
      throw fail("wait-client takes a client count, 1 to 1000; got \"" + w[1] + "\"");
  } else if (w[0] == "close") {
    args(0, "close");
    c.kind = Command::Close;
  } else if (w[0] == "exit") {
    args(0, "exit");
    c.kind = Command::Exit;
  } else {
    throw fail("unknown command \"" + w[0] +
               "\"; known: motion, press, release, device-remove, device-add, sleep, "
               "wait-client, close, exit");
  }
  return c;
}

// Lines from a file (read and checked before the daemon listens) or from stdin as they come.
class Script {
 public:
  explicit Script(const std::string& path) {
    if (path.empty() || path == "-") {
      source_ = "stdin";
      fd_ = 0;
      return;
    }
    source_ = path;
    std::ifstream in(path);
    if (!in) throw ScriptError("cannot read the script " + path + ": " + std::strerror(errno));
    for (std::string line; std::getline(in, line);) add_line(line);
    eof_ = true;
  }
  // The fd to poll for more lines, or -1.
  int fd() const { return eof_ ? -1 : fd_; }
  void read_more() {
    std::array<char, 4096> buf{};
    const ssize_t n = ::read(fd_, buf.data(), buf.size());
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) return;
    if (n <= 0) {
      eof_ = true;
      if (!partial_.empty()) add_line(partial_);
      partial_.clear();
      return;
    }
    partial_.append(buf.data(), static_cast<std::size_t>(n));
    for (auto nl = partial_.find('\n'); nl != std::string::npos; nl = partial_.find('\n')) {
      add_line(partial_.substr(0, nl));
      partial_.erase(0, nl + 1);
    }
  }
  bool empty() const { return commands_.empty(); }
  bool finished() const { return eof_ && commands_.empty(); }
  Command& front() { return commands_.front(); }
  void pop() { commands_.pop_front(); }

 private:
  void add_line(std::string line) {
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (auto c = parse_command(line, source_, line_no_)) commands_.push_back(*c);
  }
  std::string source_;
  int fd_ = -1;
  bool eof_ = false;
  int line_no_ = 0;
  std::string partial_;
  std::deque<Command> commands_;
};

// ---- signals ----
int g_signal_pipe[2] = {-1, -1};
extern "C" void on_signal(int) {
  const int saved = errno;
  const char b = 1;
  [[maybe_unused]] const auto n = ::write(g_signal_pipe[1], &b, 1);
  errno = saved;
}

// ---- the daemon ----
struct Options {
  std::string socket;
  std::string device_name = "3Dconnexion SpaceMouse Compact";
  std::string device_path = "/dev/input/by-id/usb-3Dconnexion_SpaceMouse_Compact-event-if00";
  int buttons = 2;
  int max_proto = kMaxProto;
  int grace_ms = 1000;
  bool quiet = false;
};

// Settings spacenavd keeps in its configuration: stored and reported, never applied to events.
struct Config {
  float sens = 1.0f;
  std::array<float, 6> sens_axis{1, 1, 1, 1, 1, 1};
  std::array<std::int32_t, kMaxAxes> deadzone{};
  std::array<std::int32_t, 6> invert{};
  std::array<std::int32_t, kMaxAxes> axismap{};
  std::array<std::int32_t, kMaxButtons> bnmap{};
  std::array<std::int32_t, kMaxButtons> bnaction{};
  std::array<std::int32_t, kMaxButtons> kbmap{};
  std::int32_t swapyz = 0, led = 1, grab = 1, repeat = 0;
  std::string serdev;
  Config() {
    for (int i = 0; i < kMaxAxes; ++i) axismap[i] = i < 6 ? i : -1;
    for (int i = 0; i < kMaxButtons; ++i) bnmap[i] = i;
  }
};

// A chunked string being received (client name, serial device).
struct StringIn {
  std::string text;
  int expect = -1;  // bytes still to come; -1 when none is under way
  // True when complete; throws std::runtime_error on a malformed chunk.
  bool feed(const Frame& f) {
    const bool first = (f.data[6] & kContBit) == 0;
    const int left = f.data[6] & 0xffff;
    if (f.data[6] < 0) throw std::runtime_error("negative string length");
    if (first) {
      text.clear();
      expect = left;
    } else if (expect < 0 || left != expect) {
      throw std::runtime_error("string continuation out of sequence");
    }
    const int n = std::min(left, kChunk);
    text.append(reinterpret_cast<const char*>(f.data.data()), static_cast<std::size_t>(n));
    expect -= n;
    if (expect > 0) return false;
    expect = -1;
    return true;
  }
};

struct Client {
  int fd = -1;
  int id = 0;
  int proto = 0;
  unsigned evmask = kMaskMotion | kMaskButton;
  float sens = 1.0f;
  std::string in;  // bytes received, not yet a whole message
  StringIn name_in, serdev_in;
  std::string name;
  bool ready = false;
  Clock::time_point last_message;
  std::string gone;  // why it is to be dropped; empty while connected
};

class Daemon {
 public:
  explicit Daemon(Options o) : opt_(std::move(o)), device_name_(opt_.device_name) {}
  ~Daemon() { shutdown(); }

  void listen() {
    sockaddr_un addr{};
    if (opt_.socket.size() >= sizeof addr.sun_path)
      throw std::runtime_error("socket path too long for a UNIX socket (" +
                               std::to_string(sizeof addr.sun_path - 1) +
                               " bytes at most): " + opt_.socket);
    struct stat st {};
    if (::lstat(opt_.socket.c_str(), &st) == 0) {
      if (!S_ISSOCK(st.st_mode))
        throw std::runtime_error(opt_.socket + " exists and is not a socket; not removing it");
      ::unlink(opt_.socket.c_str());  // stale, or a daemon we replace, as spacenavd does
    }
    lsock_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (lsock_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, opt_.socket.c_str(), opt_.socket.size());
    if (::bind(lsock_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0)
      throw std::runtime_error("cannot bind " + opt_.socket + ": " + std::strerror(errno));
    if (::lstat(opt_.socket.c_str(), &st) == 0) bound_ = {st.st_dev, st.st_ino};
    if (::listen(lsock_, 16) != 0)
      throw std::runtime_error(std::string("listen: ") + std::strerror(errno));
    std::cout << "listening on " << opt_.socket << std::endl;
  }

  // Until `exit`, a signal or a failing stdin script; the exit code.
  int run(Script& script) {
    for (;;) {
      if (!advance(script)) return 0;
      const int timeout = poll_timeout();
      std::vector<pollfd> fds;
      fds.push_back({g_signal_pipe[0], POLLIN, 0});
      fds.push_back({lsock_, POLLIN, 0});
      const int script_fd = script.empty() ? script.fd() : -1;
      fds.push_back({script_fd, POLLIN, 0});
      for (const auto& c : clients_) fds.push_back({c->fd, POLLIN, 0});
      const int r = ::poll(fds.data(), fds.size(), timeout);
      if (r < 0 && errno != EINTR)
        throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
      if (r <= 0) {
        check_grace();
        continue;
      }
      if (fds[0].revents) {
        log("signal received, exiting");
        return 0;
      }
      if (fds[1].revents & POLLIN) accept_clients();
      if (script_fd >= 0 && fds[2].revents) script.read_more();
      for (std::size_t i = 3; i < fds.size(); ++i)
        if (fds[i].revents) receive(*clients_[i - 3]);
      sweep();
      check_grace();
    }
  }

  void shutdown() {
    for (auto& c : clients_) ::close(c->fd);
    clients_.clear();
    if (lsock_ >= 0) {
      ::close(lsock_);
      lsock_ = -1;
      // Only our own socket: a daemon started after us on the same path keeps its own.
      struct stat st {};
      if (::lstat(opt_.socket.c_str(), &st) == 0 && bound_ && bound_->first == st.st_dev &&
          bound_->second == st.st_ino)
        ::unlink(opt_.socket.c_str());
    }
  }

 private:
  void log(const std::string& s) const {
    if (!opt_.quiet) std::cerr << "dmu-fake-spacenavd: " << s << std::endl;
  }

  // Runs the script as far as it can go now; false on `exit`.
  bool advance(Script& script) {
    while (!script.empty()) {
      Command& c = script.front();
      switch (c.kind) {
        case Command::Sleep:
          if (!sleep_until_) sleep_until_ = Clock::now() + std::chrono::milliseconds(c.value);
          if (Clock::now() < *sleep_until_) return true;
          sleep_until_.reset();
          break;
        case Command::WaitClient:
          if (ready_count() < c.value) return true;
          break;
        case Command::Motion:
          broadcast_motion(c.axes);
          break;
        case Command::Press:
        case Command::Release: {
          Frame f;
          f.type = c.kind == Command::Press ? kUevPress : kUevRelease;
          f.data[0] = static_cast<std::int32_t>(c.value);
          for (auto& cl : clients_)
            if (cl->evmask & kMaskButton) send(*cl, f);
          break;
        }
        case Command::DeviceRemove:
          if (!device_present_) {
            log("device-remove (script line " + std::to_string(c.line) + "): no device; ignored");
            break;
          }
          device_present_ = false;
          broadcast_device(kDevRm);
          std::cout << "device removed: id " << device_id_ << std::endl;
          break;
        case Command::DeviceAdd:
          // One device at a time: adding while one is present replaces it, without a removal.
          if (!c.name.empty()) device_name_ = c.name;
          device_present_ = true;
          device_id_ = next_device_id_++;  // spacenavd numbers its devices from 0 on
          broadcast_device(kDevAdd);
          std::cout << "device added: id " << device_id_ << " name " << device_name_ << std::endl;
          break;
        case Command::Close:
          for (auto& cl : clients_)
            if (cl->gone.empty()) cl->gone = "closed by the script";
          break;
        case Command::Exit:
          log("exit (script line " + std::to_string(c.line) + ")");
          return false;
      }
      script.pop();
      sweep();
    }
    if (script.finished() && !script_done_) {
      script_done_ = true;
      std::cout << "script done" << std::endl;
    }
    return true;
  }

  int poll_timeout() const {
    std::optional<Clock::time_point> wake = sleep_until_;
    for (const auto& c : clients_)
      if (!c->ready) {
        const auto t = c->last_message + std::chrono::milliseconds(opt_.grace_ms);
        if (!wake || t < *wake) wake = t;
      }
    if (!wake) return -1;
    const auto ms = std::chrono::ceil<std::chrono::milliseconds>(*wake - Clock::now()).count();
    return static_cast<int>(std::clamp<long long>(ms, 0, 60'000));
  }

  long ready_count() const {
    return std::count_if(clients_.begin(), clients_.end(),
                         [](const auto& c) { return c->ready && c->gone.empty(); });
  }

  void set_ready(Client& c, const std::string& how) {
    if (c.ready) return;
    c.ready = true;
    std::cout << "client ready: #" << c.id << " protocol " << c.proto << " name "
              << (c.name.empty() ? "-" : c.name) << " (" << how << ")" << std::endl;
  }

  void check_grace() {
    const auto now = Clock::now();
    for (auto& c : clients_)
      if (!c->ready && c->gone.empty() &&
          now - c->last_message >= std::chrono::milliseconds(opt_.grace_ms))
        set_ready(*c, "quiet for " + std::to_string(opt_.grace_ms) + " ms");
  }

  void broadcast_motion(const std::array<std::int32_t, 6>& axes) {
    const auto now = Clock::now();
    Frame f;
    f.type = kUevMotion;
    // spacenavd reports the milliseconds since the previous motion event.
    if (last_motion_)
      f.data[6] = static_cast<std::int32_t>(std::min<long long>(
          std::chrono::duration_cast<std::chrono::milliseconds>(now - *last_motion_).count(),
          std::numeric_limits<std::int32_t>::max()));
    last_motion_ = now;
    for (auto& c : clients_) {
      if (!(c->evmask & kMaskMotion)) continue;
      Frame g = f;
      for (int i = 0; i < 6; ++i) {  // scaled by the client's sensitivity, as spacenavd does
        const double v = static_cast<double>(static_cast<float>(axes[i]) * c->sens);
        g.data[i] = static_cast<std::int32_t>(
            std::clamp(v, double(std::numeric_limits<std::int32_t>::min()),
                       double(std::numeric_limits<std::int32_t>::max())));
      }
      send(*c, g);
    }
  }

  void broadcast_device(std::int32_t op) {
    Frame f;
    f.type = kUevDev;
    f.data[0] = op;
    f.data[1] = device_id_;
    f.data[2] = kDevSpaceMouseCompact;
    f.data[3] = kUsbVendor;
    f.data[4] = kUsbProduct;
    for (auto& c : clients_)
      if (c->evmask & kMaskDev) send(*c, f);  // never set for protocol-0 clients
  }

  void accept_clients() {
    for (;;) {
      const int fd = ::accept4(lsock_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
          log(std::string("accept: ") + std::strerror(errno));
        return;
      }
      auto c = std::make_unique<Client>();
      c->fd = fd;
      c->id = ++next_id_;
      c->last_message = Clock::now();
      log("client #" + std::to_string(c->id) + " connected");
      clients_.push_back(std::move(c));
    }
  }

  void send_bytes(Client& c, const void* data, std::size_t size) {
    if (!c.gone.empty()) return;
    const char* p = static_cast<const char*>(data);
    const auto give_up = Clock::now() + std::chrono::seconds(2);
    while (size > 0) {
      const ssize_t n = ::send(c.fd, p, size, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        p += n;
        size -= static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && Clock::now() < give_up) {
        pollfd w{c.fd, POLLOUT, 0};
        ::poll(&w, 1, 100);
        continue;
      }
      c.gone = n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)
                   ? std::string("not reading its events for 2 s")
                   : std::string("write failed: ") + std::strerror(errno);
      return;
    }
  }
  void send(Client& c, const Frame& f) { send_bytes(c, &f, sizeof f); }

  void respond(Client& c, Frame f, std::int32_t status) {
    f.data[6] = status;
    send(c, f);
  }

  // As libspnav sends strings: at least one chunk, even for an empty string.
  void send_string(Client& c, std::int32_t type, const std::string& s) {
    Frame f;
    f.type = type;
    int left = static_cast<int>(std::min<std::size_t>(s.size(), 0xffff));
    std::size_t pos = 0;
    f.data[6] = left;
    do {
      f.data.fill(0);
      f.data[6] = pos == 0 ? left : (left | kContBit);
      const auto n = static_cast<std::size_t>(std::min(left, kChunk));
      std::memcpy(f.data.data(), s.data() + pos, n);
      send(c, f);
      pos += n;
      left -= static_cast<int>(n);
    } while (left > 0);
  }

  void receive(Client& c) {
    if (!c.gone.empty()) return;
    std::array<char, 4096> buf{};
    const ssize_t n = ::recv(c.fd, buf.data(), buf.size(), MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
    if (n <= 0) {
      c.gone =
          n == 0 ? "closed by the client" : std::string("read failed: ") + std::strerror(errno);
      return;
    }
    c.in.append(buf.data(), static_cast<std::size_t>(n));
    c.last_message = Clock::now();
    while (c.gone.empty()) {
      if (c.proto == 0) {
        if (c.in.size() < 4) break;
        std::int32_t msg = 0;
        std::memcpy(&msg, c.in.data(), 4);
        c.in.erase(0, 4);
        handle_v0(c, msg);
      } else {
        if (c.in.size() < sizeof(Frame)) break;
        Frame f;
        std::memcpy(&f, c.in.data(), sizeof f);
        c.in.erase(0, sizeof f);
        handle_request(c, f);
      }
    }
  }

  void handle_v0(Client& c, std::int32_t msg) {
    if (opt_.max_proto >= 1 && (static_cast<std::uint32_t>(msg) & 0xffffff00u) ==
                                   static_cast<std::uint32_t>(kReqTag | kReqChangeProto)) {
      c.proto = std::min(msg & 0xff, opt_.max_proto);
      const std::int32_t reply = kReqTag | kReqChangeProto | c.proto;
      send_bytes(c, &reply, sizeof reply);
      if (c.proto > 0) c.evmask = kMaskMotion | kMaskButton | kMaskDev;
      log("client #" + std::to_string(c.id) + " switched to protocol " + std::to_string(c.proto));
      return;
    }
    // A daemon older than 1.0 takes every 4 bytes for a sensitivity; the change request is a
    // NaN, which it ignores.
    const float sens = std::bit_cast<float>(msg);
    if (!std::isfinite(sens)) return;
    c.sens = sens;
    set_ready(c, "sensitivity " + std::to_string(sens));
  }

  void handle_request(Client& c, Frame f) {
    static_assert(kMaxAxes == kMaxButtons);
    const auto index_ok = [](std::int32_t i) { return i >= 0 && i < kMaxAxes; };
    const auto as_float = [](std::int32_t v) { return std::bit_cast<float>(v); };
    const auto as_int = [](float v) { return std::bit_cast<std::int32_t>(v); };
    auto& d = f.data;
    switch (f.type & 0xffff) {
      case kSetName:
        try {
          if (c.name_in.feed(f)) {
            c.name = c.name_in.text;
            log("client #" + std::to_string(c.id) + " name: " + c.name);
            set_ready(c, "named");
          }
        } catch (const std::exception& e) {
          log("client #" + std::to_string(c.id) + ": bad client name chunk: " + e.what());
          c.name_in = {};
        }
        return;  // no response, as in spacenavd
      case kSetSens:
        if (!std::isfinite(as_float(d[0]))) return respond(c, f, -1);
        c.sens = as_float(d[0]);
        return respond(c, f, 0);
      case kGetSens:
        d[0] = as_int(c.sens);
        return respond(c, f, 0);
      case kSetEvmask:
        c.evmask = static_cast<unsigned>(d[0]);
        std::cout << "client #" << c.id << " event mask 0x" << std::hex << c.evmask << std::dec
                  << std::endl;
        return respond(c, f, 0);
      case kGetEvmask:
        d[0] = static_cast<std::int32_t>(c.evmask);
        return respond(c, f, 0);
      case kDevName:
        if (!device_present_) return respond(c, f, -1);
        return send_string(c, f.type, device_name_);
      case kDevPath:
        if (!device_present_) return respond(c, f, -1);
        return send_string(c, f.type, opt_.device_path);
      case kDevNaxes:
        if (!device_present_) return respond(c, f, -1);
        d[0] = 6;
        return respond(c, f, 0);
      case kDevNbuttons:
        if (!device_present_) return respond(c, f, -1);
        d[0] = opt_.buttons;
        return respond(c, f, 0);
      case kDevUsbid:
        if (!device_present_) return respond(c, f, -1);
        d[0] = kUsbVendor;
        d[1] = kUsbProduct;
        return respond(c, f, 0);
      case kDevType:
        if (!device_present_) return respond(c, f, -1);
        d[0] = kDevSpaceMouseCompact;
        return respond(c, f, 0);
      case kScfgSens:
        if (!std::isfinite(as_float(d[0]))) return respond(c, f, -1);
        cfg_.sens = as_float(d[0]);
        return respond(c, f, 0);
      case kGcfgSens:
        d[0] = as_int(cfg_.sens);
        return respond(c, f, 0);
      case kScfgSensAxis:
        for (int i = 0; i < 6; ++i)
          if (!std::isfinite(as_float(d[i]))) return respond(c, f, -1);
        for (int i = 0; i < 6; ++i) cfg_.sens_axis[i] = as_float(d[i]);
        return respond(c, f, 0);
      case kGcfgSensAxis:
        for (int i = 0; i < 6; ++i) d[i] = as_int(cfg_.sens_axis[i]);
        return respond(c, f, 0);
      case kScfgDeadzone:
        if (!index_ok(d[0])) return respond(c, f, -1);
        cfg_.deadzone[d[0]] = d[1];
        return respond(c, f, 0);
      case kGcfgDeadzone:
        if (!index_ok(d[0])) return respond(c, f, -1);
        d[1] = cfg_.deadzone[d[0]];
        return respond(c, f, 0);
      case kScfgInvert:
        for (int i = 0; i < 6; ++i) cfg_.invert[i] = d[i] ? 1 : 0;
        return respond(c, f, 0);
      case kGcfgInvert:
        for (int i = 0; i < 6; ++i) d[i] = cfg_.invert[i];
        return respond(c, f, 0);
      case kScfgAxismap:
        if (!index_ok(d[0]) || d[1] < -1 || d[1] >= 6) return respond(c, f, -1);
        cfg_.axismap[d[0]] = d[1];
        return respond(c, f, 0);
      case kGcfgAxismap:
        if (!index_ok(d[0])) return respond(c, f, -1);
        d[1] = cfg_.axismap[d[0]];
        return respond(c, f, 0);
      case kScfgBnmap:
        if (!index_ok(d[0]) || !index_ok(d[1])) return respond(c, f, -1);
        cfg_.bnmap[d[0]] = d[1];
        return respond(c, f, 0);
      case kGcfgBnmap:
        if (!index_ok(d[0])) return respond(c, f, -1);
        d[1] = cfg_.bnmap[d[0]];
        return respond(c, f, 0);
      case kScfgBnaction:
        if (!index_ok(d[0]) || d[1] < 0 || d[1] >= kBnActions) return respond(c, f, -1);
        cfg_.bnaction[d[0]] = d[1];
        return respond(c, f, 0);
      case kGcfgBnaction:
        if (!index_ok(d[0])) return respond(c, f, -1);
        d[1] = cfg_.bnaction[d[0]];
        return respond(c, f, 0);
      case kScfgKbmap:
        if (!index_ok(d[0])) return respond(c, f, -1);
        cfg_.kbmap[d[0]] = d[1];
        return respond(c, f, 0);
      case kGcfgKbmap:
        if (!index_ok(d[0])) return respond(c, f, -1);
        d[1] = cfg_.kbmap[d[0]];
        return respond(c, f, 0);
      case kScfgSwapyz:
        cfg_.swapyz = d[0] ? 1 : 0;
        return respond(c, f, 0);
      case kGcfgSwapyz:
        d[0] = cfg_.swapyz;
        return respond(c, f, 0);
      case kScfgLed:
        if (d[0] < 0 || d[0] > 2) return respond(c, f, -1);
        cfg_.led = d[0];
        return respond(c, f, 0);
      case kGcfgLed:
        d[0] = cfg_.led;
        return respond(c, f, 0);
      case kScfgGrab:
        cfg_.grab = d[0] ? 1 : 0;
        return respond(c, f, 0);
      case kGcfgGrab:
        d[0] = cfg_.grab;
        return respond(c, f, 0);
      case kScfgSerdev:
        try {
          if (c.serdev_in.feed(f)) cfg_.serdev = c.serdev_in.text;
        } catch (const std::exception& e) {
          log("client #" + std::to_string(c.id) + ": bad serial device chunk: " + e.what());
          c.serdev_in = {};
        }
        return;  // no response, as in spacenavd
      case kGcfgSerdev:
        return send_string(c, f.type, cfg_.serdev);
      case kScfgRepeat:
        cfg_.repeat = d[0];
        return respond(c, f, 0);
      case kGcfgRepeat:
        d[0] = cfg_.repeat;
        return respond(c, f, 0);
      case kCfgSave:  // nothing to save to: the settings live as long as the daemon
        return respond(c, f, 0);
      case kCfgRestore:
      case kCfgReset:
        cfg_ = Config{};
        return respond(c, f, 0);
      default: {
        std::ostringstream os;
        os << "client #" << c.id << ": unknown request 0x" << std::hex << (f.type & 0xffff);
        log(os.str());
        return respond(c, f, -1);
      }
    }
  }

  void sweep() {
    for (auto it = clients_.begin(); it != clients_.end();) {
      if ((*it)->gone.empty()) {
        ++it;
        continue;
      }
      log("client #" + std::to_string((*it)->id) + " disconnected (" + (*it)->gone + ")");
      ::close((*it)->fd);
      it = clients_.erase(it);
    }
  }

  Options opt_;
  Config cfg_;
  std::string device_name_;
  bool device_present_ = true;
  std::int32_t device_id_ = 0;
  std::int32_t next_device_id_ = 1;
  int lsock_ = -1;
  std::optional<std::pair<dev_t, ino_t>> bound_;
  int next_id_ = 0;
  std::vector<std::unique_ptr<Client>> clients_;
  std::optional<Clock::time_point> sleep_until_;
  std::optional<Clock::time_point> last_motion_;
  bool script_done_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dmu-fake-spacenavd: a fake spacenavd for tests. Listens on a UNIX socket, speaks\n"
      "spacenavd's protocol (0 and 1, as spacenavd 1.x) to any number of clients, e.g.\n"
      "libspnav, and plays a script of SpaceMouse events to all of them."};
  Options opt;
  std::string script_path;
  app.add_option("--socket", opt.socket, "socket path (default: $SPNAV_SOCKET)");
  app.add_option("--script", script_path, "script file (default: stdin)");
  app.add_option("--device-name", opt.device_name, "device name reported to clients")
      ->capture_default_str();
  app.add_option("--buttons", opt.buttons, "button count reported to clients")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxButtons));
  app.add_option("--max-proto", opt.max_proto,
                 "highest protocol to accept: 1 as spacenavd >= 1.0, 0 as older daemons")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxProto));
  app.add_option("--grace-ms", opt.grace_ms,
                 "a client silent this long after connecting counts as ready")
      ->capture_default_str()
      ->check(CLI::Range(0, 600'000));
  app.add_flag("-q,--quiet", opt.quiet, "no client log on stderr");
  app.footer(
      "Script, one command a line, '#' starts a comment:\n"
      "  motion TX TY TZ RX RY RZ   a motion event (integers, about +-350 at full deflection)\n"
      "  press N | release N        a button event\n"
      "  device-remove              the device is unplugged (a device event, protocol 1)\n"
      "  device-add [NAME]          a device is plugged in, named NAME (default: the last)\n"
      "  sleep MS                   pause, still serving clients\n"
      "  wait-client [N]            until N clients (default 1) finished their handshake\n"
      "  close                      disconnect every client\n"
      "  exit                       stop (also on SIGTERM, SIGINT); removes the socket\n"
      "Events go to every connected client whose event mask selects them. After the script's\n"
      "last line the daemon keeps serving clients until exit or a signal.\n"
      "stdout: \"listening on PATH\" once clients can connect, \"client ready: ...\" per\n"
      "handshake, \"client #N event mask 0xM\" per mask change, \"device removed: ...\",\n"
      "\"device added: ...\", \"script done\" at the script's end.");
  CLI11_PARSE(app, argc, argv);

  if (opt.socket.empty()) {
    if (const char* env = std::getenv("SPNAV_SOCKET")) opt.socket = env;
    if (opt.socket.empty()) {
      std::cerr << "dmu-fake-spacenavd: no socket path: pass --socket PATH or set SPNAV_SOCKET\n";
      return 1;
    }
  }

  if (::pipe2(g_signal_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    std::cerr << "dmu-fake-spacenavd: pipe: " << std::strerror(errno) << "\n";
    return 1;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  try {
    Script script(script_path);
    Daemon daemon(opt);
    try {
      daemon.listen();
      return daemon.run(script);
    } catch (const ScriptError& e) {
      std::cerr << "dmu-fake-spacenavd: " << e.what() << "\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "dmu-fake-spacenavd: " << e.what() << "\n";
    return 1;
  }
}
