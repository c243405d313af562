// dmu-viewer's service end to end without DDS: a real Session and agents on threads over the
// in-process bus, the ViewerService with its real HTTP/WebSocket server, and a Beast client in
// the browser's place.

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <filesystem>
#include <fstream>
#include <thread>

#include "agent_thread.hpp"
#include "dmu/protocol/inprocess_bus.hpp"
#include "dmu/session/session.hpp"
#include "dmu/viewer/viewer_service.hpp"

namespace dmu::viewer {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;
using namespace std::chrono_literals;

const char* kScenario = R"(name: viewed
delta_pos: 0.001
delta_or: 1
stop: {max_ticks: 100000000, stall_ticks: 100000000}
environment:
  - {name: wall, box: {size: [0.1, 2, 1]}, pose: {xyz: [3, 0, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -1, upper: 2}
      - {name: y, type: translational, lower: -1, upper: 2}
    start: {x: 0, y: 0}
    geometry:
      - {box: {size: [0.2, 0.2, 0.2]}}
targets:
  - {name: far, position: [1000, 0]}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y], params: {target: far}}
  - {id: repulsion, kind: repulsion, actor: mobile, dofs: [x, y]}
)";

class ViewerService : public ::testing::Test {
 protected:
  void SetUp() override {
    web_ = std::filesystem::temp_directory_path() / ("dmu-viewer-test-" + std::to_string(getpid()));
    std::filesystem::create_directories(web_);
    std::ofstream(web_ / "index.html") << "<!doctype html><title>dmu-viewer</title>";
    SessionOptions o;
    o.session_id = "viewed";
    session_ = std::make_unique<Session>(parse_scenario(kScenario, "test"), server_, o);
    session_thread_ = std::thread([this] { session_->run(stop_session_); });
    attraction_ = std::make_unique<test::AgentThread>(bus_, "attraction", "attraction");
    repulsion_ = std::make_unique<test::AgentThread>(bus_, "repulsion", "repulsion");
    ServiceOptions so;
    so.issuer = "viewer-test";
    service_ = std::make_unique<dmu::viewer::ViewerService>(viewer_bus_, "127.0.0.1", 0, web_, so);
    service_thread_ = std::thread([this] { service_->run(stop_service_); });
  }
  void TearDown() override {
    stop_service_ = true;
    if (service_thread_.joinable()) service_thread_.join();
    service_.reset();
    stop_session_ = true;
    if (session_thread_.joinable()) session_thread_.join();
    attraction_.reset();
    repulsion_.reset();
    std::filesystem::remove_all(web_);
  }

  http::response<http::string_body> get(const std::string& target) {
    boost::asio::io_context io;
    beast::tcp_stream stream(io);
    stream.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), service_->port()));
    http::request<http::string_body> req{http::verb::get, target, 11};
    req.set(http::field::host, "127.0.0.1");
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    http::read(stream, buffer, res);
    return res;
  }

  // A browser's socket: JSON messages in, JSON out.
  struct Browser {
    boost::asio::io_context io;
    websocket::stream<tcp::socket> ws{io};
    explicit Browser(unsigned short port) {
      ws.next_layer().connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
      // A message that never comes fails the read (and the test) instead of hanging it.
      const timeval limit{10, 0};
      setsockopt(ws.next_layer().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
      ws.handshake("127.0.0.1", "/ws");
    }
    json read() {
      beast::flat_buffer b;
      ws.read(b);
      return json::parse(beast::buffers_to_string(b.data()));
    }
    // Reads until a message of `type` (skipping others) for at most `limit` messages.
    json read_until(const std::string& type, int limit = 100000) {
      for (int i = 0; i < limit; ++i) {
        json m = read();
        if (m["type"] == type) return m;
      }
      ADD_FAILURE() << "no " << type << " message";
      return {};
    }
    void send(const json& m) { ws.write(boost::asio::buffer(m.dump())); }
  };

  std::filesystem::path web_;
  InProcessBus bus_;
  InProcessBus::Server server_{bus_};
  InProcessBus::Viewer viewer_bus_{bus_};
  std::unique_ptr<Session> session_;
  std::atomic<bool> stop_session_{false}, stop_service_{false};
  std::thread session_thread_, service_thread_;
  std::unique_ptr<test::AgentThread> attraction_, repulsion_;
  std::unique_ptr<dmu::viewer::ViewerService> service_;
};

TEST_F(ViewerService, ServesThePageTheSceneAndTheMeshes) {
  EXPECT_EQ(get("/").body(), "<!doctype html><title>dmu-viewer</title>");
  EXPECT_EQ(get("/index.html?x=1").result_int(), 200);
  EXPECT_EQ(get("/missing.js").result_int(), 404);
  EXPECT_EQ(get("/../etc/passwd").result_int(), 400);
  EXPECT_EQ(get("//etc/passwd").result_int(), 400);  // an absolute path once the root's / is cut
  EXPECT_EQ(get("/%2e%2e/etc/passwd").result_int(), 404);  // not decoded: no such file
  std::filesystem::create_symlink("/etc", web_ / "out");
  EXPECT_EQ(get("/out/passwd").result_int(), 404);  // a link out of the folder
  // The scene once the session has published it.
  http::response<http::string_body> scene;
  for (auto until = Clock::now() + 10s; Clock::now() < until;) {
    scene = get("/api/scene");
    if (scene.result_int() == 200) break;
    EXPECT_EQ(scene.result_int(), 503);
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(scene.result_int(), 200);
  const json m = json::parse(scene.body());
  EXPECT_EQ(m["session_id"], "viewed");
  ASSERT_EQ(m["bodies"].size(), 2u);
  const auto mesh = get(m["bodies"][0]["mesh"].get<std::string>());
  EXPECT_EQ(mesh.result_int(), 200);
  EXPECT_EQ(mesh.body().size(), 12 * (m["bodies"][0]["vertex_count"].get<std::size_t>() +
                                      m["bodies"][0]["triangle_count"].get<std::size_t>()));
  EXPECT_EQ(get("/api/mesh/viewed/9").result_int(), 404);
  EXPECT_EQ(get("/api/mesh/other/0").result_int(), 404);
  EXPECT_EQ(get("/api/nothing").result_int(), 404);
  EXPECT_EQ(json::parse(get("/api/health").body())["session"], "viewed");
}

TEST_F(ViewerService, ABrowserGetsTheSceneThenStatesAndItsControlsAreAnswered) {
  Browser browser(service_->port());
  EXPECT_EQ(browser.read()["type"], "hello");
  const json scene = browser.read_until("scene");
  EXPECT_EQ(scene["session_id"], "viewed");
  json state = browser.read_until("state");
  const auto first_tick = state["tick"].get<std::uint64_t>();
  // The same tick may come again (with an agent's newer display); then later ones.
  for (int i = 0; i < 1000 && state["tick"].get<std::uint64_t>() <= first_tick; ++i)
    state = browser.read_until("state");
  EXPECT_GT(state["tick"].get<std::uint64_t>(), first_tick);
  EXPECT_EQ(state["poses"].size(), 2u);

  browser.send({{"type", "control"}, {"id", 5}, {"command", "pause"}, {"agent", "attraction"}});
  json answer = browser.read_until("answer");
  EXPECT_EQ(answer["id"], 5);
  EXPECT_EQ(answer["ok"], true) << answer.dump();
  // The blackboard's table says so.
  bool paused = false;
  for (auto until = Clock::now() + 10s; !paused && Clock::now() < until;) {
    const json st = browser.read_until("status");
    for (const auto& row : st["agents"])
      if (row["id"] == "attraction") paused = row["paused"].get<bool>();
  }
  EXPECT_TRUE(paused);

  browser.send(
      {{"type", "control"}, {"id", 6}, {"command", "rate"}, {"agent", "nobody"}, {"rate", 2}});
  answer = browser.read_until("answer");
  EXPECT_EQ(answer["id"], 6);
  EXPECT_EQ(answer["ok"], false);  // the blackboard refuses: no such agent
  EXPECT_NE(answer["text"].get<std::string>().find("nobody"), std::string::npos) << answer.dump();

  browser.send({{"type", "control"}, {"id", 7}, {"command", "fly"}});
  answer = browser.read_until("answer");
  EXPECT_EQ(answer["id"], 7);
  EXPECT_EQ(answer["ok"], false);

  browser.send({{"type", "control"},
                {"id", 8},
                {"command", "add_waypoint"},
                {"actor", "mobile"},
                {"position", {0.5, 0.5}}});
  answer = browser.read_until("answer");
  EXPECT_EQ(answer["ok"], true) << answer.dump();
  bool placed = false;
  for (auto until = Clock::now() + 10s; !placed && Clock::now() < until;) {
    const json st = browser.read_until("state");
    placed = !st["waypoints"].empty() && st["waypoints"][0]["position"][0] == 0.5;
  }
  EXPECT_TRUE(placed);
}

TEST_F(ViewerService, APageOfAnotherOriginMayNotConnect) {
  boost::asio::io_context io;
  websocket::stream<tcp::socket> ws{io};
  ws.next_layer().connect(
      tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), service_->port()));
  ws.set_option(websocket::stream_base::decorator(
      [](websocket::request_type& req) { req.set(http::field::origin, "http://evil.example"); }));
  beast::error_code ec;
  ws.handshake("127.0.0.1", "/ws", ec);
  EXPECT_TRUE(ec);  // 403
  // The viewer's own page (same host) may.
  const std::string host = "127.0.0.1:" + std::to_string(service_->port());
  websocket::stream<tcp::socket> own{io};
  own.next_layer().connect(
      tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), service_->port()));
  own.set_option(websocket::stream_base::decorator(
      [&](websocket::request_type& req) { req.set(http::field::origin, "http://" + host); }));
  own.handshake(host, "/ws", ec);
  EXPECT_FALSE(ec) << ec.message();
}

TEST_F(ViewerService, SeveralBrowsersWatchAtOnceAndALateOneGetsTheRecentEvents) {
  Browser a(service_->port());
  a.read_until("state");
  Browser b(service_->port());
  EXPECT_EQ(b.read()["type"], "hello");
  EXPECT_EQ(b.read()["type"], "scene");
  EXPECT_EQ(b.read()["type"], "status");
  const json e = b.read();
  EXPECT_EQ(e["type"], "event");  // session-started, agents joined: the recent ones
  b.read_until("state");
  a.read_until("state");
}

}  // namespace
}  // namespace dmu::viewer
