#pragma once
// HTTP and WebSocket for the viewer's browsers (Boost.Beast; no HTTP parsing of our own). One
// thread runs every connection; every handler runs on it, so they need no locking among
// themselves, and run_on_server() lets other threads join them there.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace dmu::viewer {

struct HttpAnswer {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

struct WebHandlers {
  // GET /api/... (the path with the query cut off).
  std::function<HttpAnswer(const std::string& path)> api;
  // A browser's WebSocket is open: the messages it gets first, in order.
  std::function<std::vector<std::string>(std::uint64_t client)> greeting;
  // A text message from a browser.
  std::function<void(std::uint64_t client, const std::string& text)> message;
};

class WebServer {
 public:
  // Listens on address:port (port 0: any free one) and serves files under `web_root`.
  // Throws std::runtime_error when it cannot listen.
  WebServer(const std::string& address, unsigned short port, std::filesystem::path web_root,
            WebHandlers handlers);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  unsigned short port() const;

  // Runs `f` on the server's thread, after what is already queued there.
  void run_on_server(std::function<void()> f);

  // On the server's thread only (in a handler or run_on_server):
  // to every browser, in order, never dropped (drop_latest: and a state not sent yet is
  // dropped, as `text` replaces what it was about: a new scene);
  void broadcast(std::string text, bool drop_latest = false);
  // to every browser, replacing a state it has not been sent yet: a slow browser gets the
  // newest, not a backlog;
  void broadcast_latest(std::string text);
  // to one browser (gone: nothing).
  void send(std::uint64_t client, std::string text);
  std::size_t clients() const;

  struct Impl;  // opaque; public for the connection classes in web_server.cpp

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dmu::viewer
