#pragma once
// dmu-viewer's work between the blackboard and the browsers: what arrives on the ViewerBus
// goes into the ViewerModel and out to every browser; a browser's control goes to the
// blackboard and its answer back to that browser. No DDS here: the bus is an interface.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>

#include "dmu/protocol/bus.hpp"
#include "dmu/viewer/viewer_model.hpp"
#include "dmu/viewer/web_server.hpp"

namespace dmu::viewer {

struct ServiceOptions {
  std::string issuer = "dmu-viewer";           // the control messages' issuer
  std::string blackboard_hint;                 // added to "no blackboard" answers (the domain)
  std::chrono::milliseconds state_period{16};  // at most ~60 states a second to the browsers
  std::chrono::milliseconds answer_timeout{5000};
  std::size_t events_kept = 200;  // the last events a browser gets when it connects
};

class ViewerService {
 public:
  // Starts serving on `address:port` (0: any free port) the page under `web_root`.
  ViewerService(ViewerBus& bus, const std::string& address, unsigned short port,
                std::filesystem::path web_root, ServiceOptions options = {});
  ~ViewerService();

  unsigned short port() const { return server_->port(); }
  // Takes what the bus brings and passes it on until `stop` is set.
  void run(const std::atomic<bool>& stop);

 private:
  // All on the web server's thread.
  void apply(ViewerUpdate update);
  std::vector<std::string> greeting(std::uint64_t client) const;
  void on_message(std::uint64_t client, const std::string& text);
  void answer(std::uint64_t client, std::optional<std::int64_t> id, bool ok, std::string_view text,
              std::optional<std::uint64_t> tick = std::nullopt);
  HttpAnswer api(const std::string& path) const;
  void expire_answers();

  struct Waiting {
    std::uint64_t client;
    std::optional<std::int64_t> id;
    Clock::time_point deadline;
  };
  ViewerBus& bus_;
  ServiceOptions options_;
  ViewerModel model_;
  std::optional<std::string> status_;
  std::deque<std::string> events_;
  std::map<std::uint64_t, Waiting> waiting_;  // by command id
  std::string host_;
  std::unique_ptr<WebServer> server_;  // last: stopped first, while the rest still exists
};

}  // namespace dmu::viewer
