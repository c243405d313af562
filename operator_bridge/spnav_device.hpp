#pragma once
// A SpaceMouse through spacenavd, read with libspnav (the real library, linked): the operator
// bridge's device side. Events come out as dmu::InputEvent (core/operator_input.hpp).
//
// libspnav keeps its connection in global state: one connection per process, shared by every
// caller of spnav_*(). Hence at most one SpnavDevice may be open in a process at a time (a
// second open() is refused with a reason), the class is neither copyable nor movable, and
// nothing else in the process may call spnav_open()/spnav_close() while a device is open.
// Not thread-safe: use one device from one thread.

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "dmu/agents/operator_input.hpp"

namespace dmu {

class SpnavDevice {
 public:
  // The socket libspnav 1.0 tries first: $SPNAV_SOCKET when set, else the default
  // /var/run/spnav.sock (libspnav then also reads "socket = PATH" from /etc/spnavrc).
  static constexpr const char* kDefaultSocket = "/var/run/spnav.sock";
  static std::string configured_socket();

  SpnavDevice() = default;
  ~SpnavDevice();
  SpnavDevice(const SpnavDevice&) = delete;
  SpnavDevice& operator=(const SpnavDevice&) = delete;
  SpnavDevice(SpnavDevice&&) = delete;
  SpnavDevice& operator=(SpnavDevice&&) = delete;

  // Connects to spacenavd (closing this device's previous connection first), negotiates the
  // protocol, asks for motion, button and device (hot-plug) events, reads the device name and
  // names the client "dmu-operator". False with a reason the user can act on, e.g. "no
  // spacenavd at /var/run/spnav.sock: start spacenavd, or set SPNAV_SOCKET to its socket".
  // When SPNAV_SOCKET is set, only that socket is accepted: libspnav would silently fall back
  // to /etc/spnavrc's socket and the default one, and we would read another daemon's device.
  bool open(std::string& why);

  // Waits up to `timeout` for input, then appends every pending motion, press and release
  // event to `out`, in order. True on a timeout without events. False when the connection is
  // lost (daemon killed or socket closed) or the device is not open; events that arrived
  // before the loss are still appended. After false, close() and open() again to reconnect.
  // Device events (protocol 1 only; a protocol-0 daemon sends none): spacenavd sends no motion
  // for a device unplugged while deflected, so a removal appends a zero motion (the deadman),
  // clears device_name() and leaves news; poll() stays true, the daemon is still there. An
  // added device's name is asked for without blocking and without dropping the events
  // around it (libspnav's own requests discard what is pending on the socket); the news
  // appears once the answer is in, usually in the same call, within a second at the latest.
  bool poll(std::vector<InputEvent>& out, std::chrono::milliseconds timeout);

  // The oldest device change not yet taken, for the operator's status and log: "SpaceMouse
  // removed: input zeroed", "SpaceMouse added: 3Dconnexion SpaceMouse Compact" ("... added: a
  // device" when its name cannot be had). Nothing when none is left. Changes are kept in
  // order, the last 16 at most: call it until it gives nothing after each poll().
  std::optional<std::string> take_device_news();

  void close();

  bool is_open() const { return open_; }
  // Why the last poll() returned false ("spacenavd closed the connection", ...).
  const std::string& last_error() const { return error_; }
  // The daemon's device name ("3Dconnexion SpaceMouse Compact"), empty when the daemon speaks
  // protocol 0 (spacenavd < 1.0) or has no device; follows removals and additions.
  const std::string& device_name() const { return device_name_; }
  // The spacenavd protocol in use: 0 or 1; -1 when closed.
  int protocol() const { return protocol_; }
  // The socket the connection reached (the daemon's bound path), empty when closed.
  const std::string& socket_path() const { return socket_path_; }

 private:
  bool fail_lost(const std::string& why);
  bool read_pending(std::vector<InputEvent>& out);
  bool request_name();
  void take_name_chunk(const std::array<std::int32_t, 8>& frame);
  void check_name_deadline();
  void add_news(std::string news);

  bool open_ = false;
  bool lost_ = false;
  int fd_ = -1;
  int protocol_ = -1;
  std::string device_name_;
  std::string socket_path_;
  std::string error_;
  std::deque<std::string> news_;
  // REQ_DEV_NAME requests sent after device additions and not yet answered; only the answer
  // to the last one counts, and only while `name_wanted_` (a removal cancels it).
  int name_requests_ = 0;
  bool name_wanted_ = false;
  std::chrono::steady_clock::time_point name_deadline_{};
  std::string name_in_;  // the answer being received, in 24-byte chunks
  int name_expect_ = -1;
};

}  // namespace dmu
