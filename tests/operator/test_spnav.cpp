// SpnavDevice (the real libspnav) against the real dmu-fake-spacenavd process, one socket of
// its own per test. Synchronisation is by the daemon's handshake (wait-client) and its output
// lines, never by sleeping.

#include <gtest/gtest.h>
#include <poll.h>
#include <spnav.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "process.hpp"
#include "spnav_device.hpp"

namespace {

using namespace std::chrono_literals;
using dmu::InputEvent;
using dmu::InputKind;
using dmu::SpnavDevice;
using dmu::test::Process;
namespace fs = std::filesystem;

InputEvent motion(double tx, double ty, double tz, double rx, double ry, double rz) {
  InputEvent e;
  e.kind = InputKind::Motion;
  e.axes = {tx, ty, tz, rx, ry, rz};
  return e;
}
InputEvent button(InputKind kind, int n) {
  InputEvent e;
  e.kind = kind;
  e.button = n;
  return e;
}

struct Collected {
  std::vector<InputEvent> events;
  bool connected = true;
};

// Polls until `n` events arrived, the connection is lost or `limit` passed.
Collected collect(SpnavDevice& dev, std::size_t n, std::chrono::milliseconds limit = 10s) {
  Collected c;
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (c.events.size() < n && std::chrono::steady_clock::now() < deadline) {
    if (!dev.poll(c.events, 100ms)) {
      c.connected = false;
      break;
    }
  }
  return c;
}

// Polls until poll() reports the connection lost; false if it has not within `limit`.
bool wait_lost(SpnavDevice& dev, std::chrono::milliseconds limit = 10s) {
  return !collect(dev, static_cast<std::size_t>(-1), limit).connected;
}

class SpnavTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "dmu-spnav-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
    dir_ = tmpl;
    socket_ = (dir_ / "spnav.sock").string();
    ::setenv("SPNAV_SOCKET", socket_.c_str(), 1);
  }
  void TearDown() override {
    daemons_.clear();
    ::unsetenv("SPNAV_SOCKET");
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Starts the daemon on this test's socket without waiting for it.
  Process& launch(const std::vector<std::string>& script, std::vector<std::string> extra = {}) {
    const std::string n = std::to_string(daemons_.size() + 1);
    const fs::path script_file = dir_ / ("script" + n + ".txt");
    std::ofstream(script_file) << [&] {
      std::string s;
      for (const auto& line : script) s += line + "\n";
      return s;
    }();
    std::vector<std::string> argv = {DMU_FAKE_SPACENAVD_EXE, "--socket", socket_, "--script",
                                     script_file.string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    daemons_.push_back(std::make_unique<Process>(argv, dir_ / ("daemon" + n + ".log")));
    return *daemons_.back();
  }
  // Starts the daemon and waits until it accepts clients.
  Process& start(const std::vector<std::string>& script, std::vector<std::string> extra = {}) {
    Process& p = launch(script, std::move(extra));
    EXPECT_TRUE(p.wait_output("listening on " + socket_, 10s)) << p.output();
    return p;
  }
  void open(SpnavDevice& dev) {
    std::string why;
    ASSERT_TRUE(dev.open(why)) << why;
  }

  fs::path dir_;
  std::string socket_;
  std::vector<std::unique_ptr<Process>> daemons_;
};

TEST_F(SpnavTest, MotionArrivesWithItsValues) {
  Process& d = start({"wait-client", "motion 120 -45 300 -350 7 0"});
  SpnavDevice dev;
  open(dev);
  EXPECT_EQ(dev.protocol(), 1);
  EXPECT_EQ(dev.device_name(), "3Dconnexion SpaceMouse Compact");
  EXPECT_EQ(dev.socket_path(), socket_);
  const Collected got = collect(dev, 1);
  ASSERT_EQ(got.events.size(), 1u) << d.output();
  EXPECT_EQ(got.events[0], motion(120, -45, 300, -350, 7, 0));
  EXPECT_TRUE(d.wait_output("name dmu-operator", 5s)) << d.output();
}

TEST_F(SpnavTest, DeviceNameOfSeveralChunks) {
  const std::string name = "A fake SpaceMouse whose name takes three 24-byte chunks";
  start({"wait-client"}, {"--device-name", name});
  SpnavDevice dev;
  open(dev);
  EXPECT_EQ(dev.device_name(), name);
}

TEST_F(SpnavTest, PressAndReleaseCarryButtonNumbers) {
  Process& d = start({"wait-client", "press 0", "release 0", "press 11", "release 11"});
  SpnavDevice dev;
  open(dev);
  const Collected got = collect(dev, 4);
  const std::vector<InputEvent> want = {button(InputKind::Press, 0), button(InputKind::Release, 0),
                                        button(InputKind::Press, 11),
                                        button(InputKind::Release, 11)};
  EXPECT_EQ(got.events, want) << d.output();
}

TEST_F(SpnavTest, ManyEventsArriveInOrder) {
  std::vector<std::string> script = {"wait-client"};
  std::vector<InputEvent> want;
  for (int i = 0; i < 300; ++i) {
    if (i % 3 == 2) {
      const auto kind = i % 2 ? InputKind::Press : InputKind::Release;
      script.push_back(std::string(kind == InputKind::Press ? "press " : "release ") +
                       std::to_string(i % 7));
      want.push_back(button(kind, i % 7));
    } else {
      script.push_back("motion " + std::to_string(i) + " " + std::to_string(-i) + " " +
                       std::to_string(350 - i) + " 1 -2 " + std::to_string(i * 1000));
      want.push_back(motion(i, -i, 350 - i, 1, -2, i * 1000));
    }
    if (i == 150) script.push_back("sleep 20");
  }
  Process& d = start(script);
  SpnavDevice dev;
  open(dev);
  const Collected got = collect(dev, want.size());
  EXPECT_TRUE(got.connected) << dev.last_error();
  EXPECT_EQ(got.events, want) << d.output();
}

TEST_F(SpnavTest, KilledDaemonMakesPollReturnFalse) {
  Process& d = start({"wait-client"});
  SpnavDevice dev;
  open(dev);
  ASSERT_TRUE(d.wait_output("client ready", 10s)) << d.output();
  d.kill(SIGKILL);
  ASSERT_TRUE(d.wait_exit(5s));
  EXPECT_TRUE(wait_lost(dev)) << "poll() kept returning true after the daemon was killed";
  EXPECT_NE(dev.last_error().find("closed the connection"), std::string::npos) << dev.last_error();
  std::vector<InputEvent> out;
  EXPECT_FALSE(dev.poll(out, 0ms));  // and stays lost
  EXPECT_TRUE(out.empty());
}

TEST_F(SpnavTest, ClosedConnectionKeepsTheEventsBeforeIt) {
  Process& d = start({"wait-client", "motion 1 2 3 4 5 6", "press 2", "close"});
  SpnavDevice dev;
  open(dev);
  ASSERT_TRUE(d.wait_output("script done", 10s)) << d.output();
  const Collected got = collect(dev, static_cast<std::size_t>(-1));
  EXPECT_FALSE(got.connected);
  const std::vector<InputEvent> want = {motion(1, 2, 3, 4, 5, 6), button(InputKind::Press, 2)};
  EXPECT_EQ(got.events, want) << d.output();
}

TEST_F(SpnavTest, OpenWithoutDaemonFailsWithAReason) {
  SpnavDevice dev;
  std::string why;
  EXPECT_FALSE(dev.open(why));
  EXPECT_FALSE(dev.is_open());
  EXPECT_NE(why.find("no spacenavd at " + socket_), std::string::npos) << why;
  EXPECT_NE(why.find("SPNAV_SOCKET"), std::string::npos) << why;
  EXPECT_NE(why.find("no such file"), std::string::npos) << why;

  // A socket file nobody listens on: what a killed daemon leaves behind.
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, socket_.c_str(), sizeof addr.sun_path - 1);
  ASSERT_EQ(::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  ::close(s);
  EXPECT_FALSE(dev.open(why));
  EXPECT_NE(why.find("nothing listens there"), std::string::npos) << why;
}

TEST_F(SpnavTest, OpenWithoutDaemonNamesTheDefaultSocket) {
  ::unsetenv("SPNAV_SOCKET");
  if (fs::exists(SpnavDevice::kDefaultSocket) || fs::exists("/etc/spnavrc"))
    GTEST_SKIP() << "this machine has a spacenavd setup; not testing the default socket";
  SpnavDevice dev;
  std::string why;
  EXPECT_FALSE(dev.open(why));
  EXPECT_NE(why.find("no spacenavd at /var/run/spnav.sock"), std::string::npos) << why;
  EXPECT_NE(why.find("start spacenavd, or set SPNAV_SOCKET"), std::string::npos) << why;
}

TEST_F(SpnavTest, RestartedDaemonCanBeReopened) {
  Process& first = start({"wait-client", "motion 1 1 1 1 1 1"});
  SpnavDevice dev;
  open(dev);
  EXPECT_EQ(collect(dev, 1).events, std::vector{motion(1, 1, 1, 1, 1, 1)}) << first.output();
  first.kill(SIGKILL);  // leaves its socket file behind, which the next daemon replaces
  ASSERT_TRUE(first.wait_exit(5s));
  EXPECT_TRUE(wait_lost(dev));
  EXPECT_TRUE(fs::exists(socket_));

  Process& second = start({"wait-client", "motion 2 2 2 2 2 2"});
  open(dev);  // closes the lost connection first
  EXPECT_EQ(collect(dev, 1).events, std::vector{motion(2, 2, 2, 2, 2, 2)}) << second.output();
}

TEST_F(SpnavTest, DaemonOlderThanProtocol1StillDeliversEvents) {
  // spacenavd < 1.0 ignores libspnav's protocol request; libspnav waits 300 ms for the
  // answer, then sends the sensitivity 1.0. No client name may be sent then: such a daemon
  // would take its bytes for sensitivities and scale the motion by nonsense.
  Process& d =
      start({"wait-client", "motion 100 -100 50 -50 25 -25", "press 1"}, {"--max-proto", "0"});
  SpnavDevice dev;
  open(dev);
  EXPECT_EQ(dev.protocol(), 0);
  EXPECT_EQ(dev.device_name(), "");
  const Collected got = collect(dev, 2);
  const std::vector<InputEvent> want = {motion(100, -100, 50, -50, 25, -25),
                                        button(InputKind::Press, 1)};
  EXPECT_EQ(got.events, want) << d.output();
  EXPECT_NE(d.output().find("protocol 0 name - (sensitivity 1"), std::string::npos) << d.output();
}

TEST_F(SpnavTest, OneOpenDevicePerProcess) {
  start({"wait-client"});
  SpnavDevice a;
  SpnavDevice b;
  open(a);
  std::string why;
  EXPECT_FALSE(b.open(why));
  EXPECT_NE(why.find("single connection per process"), std::string::npos) << why;
  a.close();
  EXPECT_TRUE(b.open(why)) << why;
}

TEST_F(SpnavTest, DaemonAnswersLibspnavQueries) {
  start({"wait-client"}, {"--buttons", "5"});
  SpnavDevice dev;
  open(dev);
  EXPECT_EQ(spnav_dev_buttons(), 5);
  EXPECT_EQ(spnav_dev_axes(), 6);
  unsigned vendor = 0, product = 0;
  ASSERT_EQ(spnav_dev_usbid(&vendor, &product), 0);
  EXPECT_EQ(vendor, 0x256fu);
  EXPECT_EQ(product, 0xc635u);
  EXPECT_EQ(spnav_dev_type(), SPNAV_DEV_SMCOMP);
  std::array<char, 256> path{};
  EXPECT_GT(spnav_dev_path(path.data(), static_cast<int>(path.size())), 24);
  EXPECT_EQ(std::string(path.data()).rfind("/dev/input/", 0), 0u) << path.data();
  EXPECT_EQ(spnav_cfg_set_sens(2.5f), 0);
  EXPECT_EQ(spnav_cfg_get_sens(), 2.5f);
  EXPECT_EQ(spnav_cfg_set_deadzone(3, 7), 0);
  EXPECT_EQ(spnav_cfg_get_deadzone(3), 7);
  EXPECT_EQ(spnav_cfg_set_deadzone(99, 7), -1);  // no such axis
  EXPECT_EQ(spnav_cfg_get_serial(path.data(), static_cast<int>(path.size())), 0);
  EXPECT_EQ(spnav_cfg_reset(), 0);
  EXPECT_EQ(spnav_cfg_get_sens(), 1.0f);
}

// --- device hot-plug: spacenavd keeps running, the SpaceMouse comes and goes ---

// Polls until device news arrives (gathering the events meanwhile) or `limit` passed.
std::optional<std::string> wait_news(SpnavDevice& dev, std::vector<InputEvent>& events,
                                     std::chrono::milliseconds limit = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto news = dev.take_device_news()) return news;
    if (!dev.poll(events, 100ms)) return std::nullopt;
  }
  return std::nullopt;
}

TEST_F(SpnavTest, RemovedDeviceZeroesTheInputAndSaysSo) {
  // spacenavd sends no motion for a device unplugged while deflected; the removal must zero.
  Process& d = start({"wait-client", "motion 120 -45 300 -350 7 0", "device-remove"});
  SpnavDevice dev;
  open(dev);
  EXPECT_TRUE(d.wait_output("event mask 0x7", 5s)) << d.output();  // input and device events
  const Collected got = collect(dev, 2);
  EXPECT_TRUE(got.connected) << dev.last_error();
  const std::vector<InputEvent> want = {motion(120, -45, 300, -350, 7, 0), InputEvent{}};
  EXPECT_EQ(got.events, want) << d.output();
  EXPECT_EQ(want.back().kind, InputKind::Motion);
  EXPECT_EQ(dev.take_device_news(), "SpaceMouse removed: input zeroed");
  EXPECT_EQ(dev.take_device_news(), std::nullopt);  // taken
  EXPECT_EQ(dev.device_name(), "");
  std::vector<InputEvent> more;
  EXPECT_TRUE(dev.poll(more, 50ms)) << dev.last_error();  // the daemon is still there
  EXPECT_TRUE(more.empty());
  EXPECT_TRUE(dev.is_open());
}

TEST_F(SpnavTest, AddedDeviceIsNamedWithoutLosingEvents) {
  // The name is asked for while events keep coming; none of them may be dropped.
  std::vector<std::string> script = {"wait-client", "device-remove",
                                     "device-add 3Dconnexion SpaceMouse Pro Wireless"};
  std::vector<InputEvent> want = {InputEvent{}};
  for (int i = 1; i <= 200; ++i) {
    script.push_back("motion " + std::to_string(i) + " 0 0 0 0 " + std::to_string(-i));
    want.push_back(motion(i, 0, 0, 0, 0, -i));
  }
  script.push_back("motion 0 0 0 0 0 0");  // released right after the hot-plug
  want.push_back(motion(0, 0, 0, 0, 0, 0));
  Process& d = start(script);
  SpnavDevice dev;
  open(dev);
  std::vector<InputEvent> events;
  EXPECT_EQ(wait_news(dev, events), "SpaceMouse removed: input zeroed") << d.output();
  EXPECT_EQ(wait_news(dev, events), "SpaceMouse added: 3Dconnexion SpaceMouse Pro Wireless")
      << d.output();
  EXPECT_EQ(dev.device_name(), "3Dconnexion SpaceMouse Pro Wireless");
  const Collected rest = collect(dev, want.size() - events.size());
  EXPECT_TRUE(rest.connected) << dev.last_error();
  events.insert(events.end(), rest.events.begin(), rest.events.end());
  EXPECT_EQ(events, want) << d.output();
  EXPECT_EQ(dev.take_device_news(), std::nullopt);
  EXPECT_EQ(spnav_dev_axes(), 6);  // the stream is still in step with libspnav's requests
}

TEST_F(SpnavTest, AddedDeviceKeepsTheOldNameWhenNoneIsGiven) {
  Process& d = start({"wait-client", "device-remove", "device-add", "press 4"});
  SpnavDevice dev;
  open(dev);
  std::vector<InputEvent> events;
  EXPECT_EQ(wait_news(dev, events), "SpaceMouse removed: input zeroed") << d.output();
  EXPECT_EQ(wait_news(dev, events), "SpaceMouse added: 3Dconnexion SpaceMouse Compact")
      << d.output();
  const Collected rest = collect(dev, 2 - events.size());
  events.insert(events.end(), rest.events.begin(), rest.events.end());
  EXPECT_EQ(events, (std::vector{InputEvent{}, button(InputKind::Press, 4)})) << d.output();
}

TEST_F(SpnavTest, DeviceEventsDoNotReachProtocol0Clients) {
  Process& d = start({"wait-client", "motion 10 20 30 40 50 60", "device-remove", "device-add",
                      "motion 1 1 1 1 1 1"},
                     {"--max-proto", "0"});
  SpnavDevice dev;
  open(dev);
  ASSERT_EQ(dev.protocol(), 0);
  const Collected got = collect(dev, 2);
  EXPECT_TRUE(got.connected) << dev.last_error();
  EXPECT_EQ(got.events, (std::vector{motion(10, 20, 30, 40, 50, 60), motion(1, 1, 1, 1, 1, 1)}))
      << d.output();
  EXPECT_EQ(dev.take_device_news(), std::nullopt);
  EXPECT_TRUE(d.wait_output("device added", 5s)) << d.output();
}

// --- the daemon alone, with hand-made protocol-0 clients (libspnav < 1.0 sends nothing or a
// sensitivity, then reads 32-byte events) ---

int connect_raw(const std::string& path) {
  const int s = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  if (::connect(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(s);
    return -1;
  }
  return s;
}

std::optional<std::array<std::int32_t, 8>> read_frame(int fd, std::chrono::milliseconds limit) {
  std::array<std::int32_t, 8> f{};
  auto* p = reinterpret_cast<char*>(f.data());
  std::size_t have = 0;
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (have < sizeof f) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd pfd{fd, POLLIN, 0};
    if (left.count() <= 0 || ::poll(&pfd, 1, static_cast<int>(left.count())) <= 0)
      return std::nullopt;
    const ssize_t n = ::read(fd, p + have, sizeof f - have);
    if (n <= 0) return std::nullopt;
    have += static_cast<std::size_t>(n);
  }
  return f;
}

TEST_F(SpnavTest, FakeDaemonServesProtocol0Clients) {
  Process& d = start({"wait-client 2", "motion 100 200 -300 40 50 60", "press 3", "release 3"});
  const int a = connect_raw(socket_);
  const int b = connect_raw(socket_);
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  const float one = 1.0f, half = 0.5f;
  ASSERT_EQ(::write(a, &one, sizeof one), 4);
  ASSERT_EQ(::write(b, &half, sizeof half), 4);
  using F = std::array<std::int32_t, 8>;
  const std::vector<F> want_a = {F{0, 100, 200, -300, 40, 50, 60, 0}, F{1, 3}, F{2, 3}};
  const std::vector<F> want_b = {F{0, 50, 100, -150, 20, 25, 30, 0}, F{1, 3}, F{2, 3}};
  for (const auto& [fd, want] : {std::pair{a, want_a}, std::pair{b, want_b}}) {
    for (const auto& w : want) {
      const auto f = read_frame(fd, 10s);
      ASSERT_TRUE(f) << d.output();
      EXPECT_EQ(*f, w);
    }
  }
  ::close(a);
  ::close(b);
  EXPECT_TRUE(d.wait_output("disconnected (closed by the client)", 5s, 2)) << d.output();
}

TEST_F(SpnavTest, FakeDaemonRemovesItsSocketOnSigterm) {
  Process& d = start({});
  ASSERT_TRUE(fs::exists(socket_));
  d.kill(SIGTERM);
  EXPECT_EQ(d.wait_exit(5s), 0) << d.output();
  EXPECT_FALSE(fs::exists(socket_));
}

TEST_F(SpnavTest, FakeDaemonRejectsABadScriptLine) {
  Process& d = launch({"wait-client", "# a comment", "motion 1 2 3", "exit"});
  EXPECT_EQ(d.wait_exit(5s), 1) << d.output();
  EXPECT_NE(d.output().find("script1.txt:3: expected \"motion TX TY TZ RX RY RZ\""),
            std::string::npos)
      << d.output();
  EXPECT_FALSE(fs::exists(socket_));  // checked before listening
}

TEST_F(SpnavTest, FakeDaemonHelp) {
  Process& d = launch({}, {"--help"});
  EXPECT_EQ(d.wait_exit(5s), 0);
  EXPECT_NE(d.output().find("wait-client [N]"), std::string::npos) << d.output();
  EXPECT_NE(d.output().find("device-add [NAME]"), std::string::npos) << d.output();
}

}  // namespace
