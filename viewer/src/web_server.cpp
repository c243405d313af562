// The only translation unit with Beast in it: it takes ~10 s to compile.
#include "dmu/viewer/web_server.hpp"

#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <iostream>
#include <map>
#include <optional>
#include <thread>
#include <utility>

namespace dmu::viewer {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

constexpr std::size_t kMaxRequestBody = 64 * 1024;
constexpr std::size_t kMaxMessage = 64 * 1024;
// A browser that lets this many messages pile up has stopped reading: it is dropped.
constexpr std::size_t kMaxQueued = 20000;
constexpr auto kHttpTimeout = std::chrono::seconds(30);
// Connections at once (HTTP and WebSocket): beyond, new ones are closed at once.
constexpr std::size_t kMaxConnections = 256;

std::string_view mime_type(const std::filesystem::path& p) {
  const auto e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".map" || e == ".json") return "application/json";
  if (e == ".png") return "image/png";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".ico") return "image/x-icon";
  return "application/octet-stream";
}

}  // namespace

class WsSession;

// Counts a connection while it lives (WebServer::Impl::connections).
class ConnectionSlot {
 public:
  explicit ConnectionSlot(std::size_t& count) : count_(&count) { ++*count_; }
  ConnectionSlot(ConnectionSlot&& o) noexcept : count_(std::exchange(o.count_, nullptr)) {}
  ConnectionSlot(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(ConnectionSlot&&) = delete;
  ~ConnectionSlot() {
    if (count_) --*count_;
  }

 private:
  std::size_t* count_;
};

struct WebServer::Impl {
  net::io_context io{1};
  tcp::acceptor acceptor{io};
  net::steady_timer retry{io};
  std::filesystem::path root;  // canonical
  std::size_t connections = 0;
  WebHandlers handlers;
  std::map<std::uint64_t, std::weak_ptr<WsSession>> clients;
  std::uint64_t next_client = 1;
  std::thread thread;

  void accept();
};

// One browser's WebSocket: reads its messages, writes ours one at a time, in order, with at
// most one state (the newest) waiting.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, WebServer::Impl& server, std::uint64_t id, ConnectionSlot slot)
      : ws_(std::move(socket)), server_(server), id_(id), slot_(std::move(slot)) {}

  void start(http::request<http::string_body> request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(kMaxMessage);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->server_.clients[self->id_] = self;
      for (auto& m : self->server_.handlers.greeting(self->id_)) self->queue(std::move(m));
      self->read();
    });
  }

  void queue(std::string text) {
    if (queue_.size() >= kMaxQueued) {
      close();
      return;
    }
    queue_.push_back(std::make_shared<std::string>(std::move(text)));
    write_next();
  }

  void queue_latest(std::shared_ptr<const std::string> text) {
    latest_ = std::move(text);
    write_next();
  }

  // What replaces everything: a state not sent yet belongs to what came before.
  void drop_latest() { latest_.reset(); }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->server_.clients.erase(self->id_);
        return;
      }
      const std::string text = beast::buffers_to_string(self->buffer_.data());
      self->buffer_.consume(self->buffer_.size());
      if (self->server_.handlers.message) self->server_.handlers.message(self->id_, text);
      self->read();
    });
  }

  void write_next() {
    if (writing_ || closed_) return;
    if (!queue_.empty()) {
      current_ = std::move(queue_.front());
      queue_.pop_front();
    } else if (latest_) {
      current_ = std::move(latest_);
      latest_.reset();
    } else {
      return;
    }
    writing_ = true;
    ws_.text(true);
    ws_.async_write(net::buffer(*current_),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      self->writing_ = false;
                      self->current_.reset();
                      if (ec) {
                        self->server_.clients.erase(self->id_);
                        return;
                      }
                      self->write_next();
                    });
  }

  void close() {
    if (closed_) return;
    closed_ = true;
    server_.clients.erase(id_);
    beast::error_code ec;
    ws_.next_layer().shutdown(tcp::socket::shutdown_both, ec);
  }

  websocket::stream<tcp::socket> ws_;
  WebServer::Impl& server_;
  std::uint64_t id_;
  ConnectionSlot slot_;
  beast::flat_buffer buffer_;
  std::deque<std::shared_ptr<const std::string>> queue_;
  std::shared_ptr<const std::string> latest_;
  std::shared_ptr<const std::string> current_;  // kept alive while written
  bool writing_ = false;
  bool closed_ = false;
};

// One HTTP connection: files, /api, or the upgrade to a WebSocket on /ws.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, WebServer::Impl& server)
      : stream_(std::move(socket)), server_(server), slot_(server.connections) {}

  void read() {
    parser_.emplace();
    parser_->body_limit(kMaxRequestBody);
    stream_.expires_after(kHttpTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) {
                       if (ec) return;  // closed, timed out, or not HTTP
                       self->handle(self->parser_->release());
                     });
  }

 private:
  void handle(http::request<http::string_body> req) {
    if (websocket::is_upgrade(req)) {
      if (req.target() != "/ws") return reply(req, 404, "text/plain", "no WebSocket here\n");
      // Browsers let any page open a WebSocket anywhere: only the viewer's own page (or a
      // client that is no browser, without an Origin) may steer the session.
      if (!same_origin(req))
        return reply(req, 403, "text/plain", "a page of another origin may not connect\n");
      stream_.expires_never();
      auto ws = std::make_shared<WsSession>(stream_.release_socket(), server_,
                                            server_.next_client++, std::move(slot_));
      ws->start(std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head)
      return reply(req, 405, "text/plain", "only GET\n");
    std::string path(req.target());
    path = path.substr(0, path.find('?'));
    // Relative to the root with no way out: no "..", no "//" (an absolute path once the first
    // slash is cut, which std::filesystem would take instead of the root), no backslash.
    if (path.empty() || path[0] != '/' || path.find("..") != std::string::npos ||
        path.find("//") != std::string::npos || path.find('\\') != std::string::npos ||
        path.find('\0') != std::string::npos)
      return reply(req, 400, "text/plain", "bad path\n");
    if (path.starts_with("/api/")) {
      const HttpAnswer a = server_.handlers.api ? server_.handlers.api(path)
                                                : HttpAnswer{404, "text/plain", "not found\n"};
      return reply(req, a.status, a.content_type, a.body);
    }
    if (path == "/") path = "/index.html";
    std::error_code fs_ec;
    const std::filesystem::path file =
        std::filesystem::weakly_canonical(server_.root / path.substr(1), fs_ec);
    const auto [end, rest] =
        std::mismatch(server_.root.begin(), server_.root.end(), file.begin(), file.end());
    if (fs_ec || end != server_.root.end())  // a link out of the root
      return reply(req, 404, "text/plain", "not found: " + path + "\n");
    http::response<http::file_body> res{http::status::ok, req.version()};
    beast::error_code ec;
    res.body().open(file.c_str(), beast::file_mode::scan, ec);
    if (ec || !std::filesystem::is_regular_file(file))
      return reply(req, 404, "text/plain", "not found: " + path + "\n");
    res.set(http::field::content_type, mime_type(file));
    res.set(http::field::cache_control, "no-cache");
    res.keep_alive(req.keep_alive());
    res.prepare_payload();
    write(std::move(res), req.method() == http::verb::head);
  }

  static bool same_origin(const http::request<http::string_body>& req) {
    const auto origin = req.find(http::field::origin);
    if (origin == req.end()) return true;
    const std::string_view o = origin->value();
    const auto host = req.find(http::field::host);
    if (host == req.end()) return false;
    const std::string_view h = host->value();
    return o == "http://" + std::string(h) || o == "https://" + std::string(h);
  }

  void reply(const http::request<http::string_body>& req, int status, std::string_view type,
             std::string body) {
    http::response<http::string_body> res{static_cast<http::status>(status), req.version()};
    res.set(http::field::content_type, type);
    res.set(http::field::cache_control, "no-cache");
    res.keep_alive(req.keep_alive());
    res.body() = std::move(body);
    res.prepare_payload();
    write(std::move(res), req.method() == http::verb::head);
  }

  template <class Body>
  void write(http::response<Body> res, bool head_only) {
    auto owned = std::make_shared<http::response<Body>>(std::move(res));
    const bool keep = owned->keep_alive();
    auto done = [self = shared_from_this(), owned, keep](beast::error_code ec, std::size_t) {
      if (ec || !keep) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->read();
    };
    if (head_only) {
      auto sr = std::make_shared<http::response_serializer<Body>>(*owned);
      http::async_write_header(stream_, *sr,
                               [sr, done](beast::error_code ec, std::size_t n) { done(ec, n); });
    } else {
      http::async_write(stream_, *owned, std::move(done));
    }
  }

  beast::tcp_stream stream_;
  WebServer::Impl& server_;
  ConnectionSlot slot_;  // moved to the WebSocket on an upgrade
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

void WebServer::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec == net::error::operation_aborted) return;  // stopping
    if (ec) {
      // Out of file descriptors, typically: try again a little later rather than spin.
      std::cerr << "dmu-viewer: accept: " << ec.message() << std::endl;
      retry.expires_after(std::chrono::milliseconds(100));
      retry.async_wait([this](beast::error_code e) {
        if (!e) accept();
      });
      return;
    }
    if (connections >= kMaxConnections) {
      beast::error_code ignored;
      socket.close(ignored);
    } else {
      std::make_shared<HttpSession>(std::move(socket), *this)->read();
    }
    accept();
  });
}

WebServer::WebServer(const std::string& address, unsigned short port,
                     std::filesystem::path web_root, WebHandlers handlers)
    : impl_(std::make_unique<Impl>()) {
  std::error_code root_ec;
  impl_->root = std::filesystem::canonical(web_root, root_ec);
  if (root_ec)
    throw std::runtime_error("the page's folder '" + web_root.string() +
                             "' cannot be read: " + root_ec.message());
  impl_->handlers = std::move(handlers);
  beast::error_code ec;
  const auto ip = net::ip::make_address(address, ec);
  if (ec) throw std::runtime_error("--bind: '" + address + "' is not an IP address");
  const tcp::endpoint endpoint{ip, port};
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(endpoint, ec);
  if (!ec) impl_->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("cannot listen on " + address + ":" + std::to_string(port) + ": " +
                             ec.message());
  impl_->accept();
  impl_->thread = std::thread([this] { impl_->io.run(); });
}

WebServer::~WebServer() {
  net::post(impl_->io, [this] {
    beast::error_code ec;
    impl_->acceptor.close(ec);
    impl_->io.stop();
  });
  if (impl_->thread.joinable()) impl_->thread.join();
}

unsigned short WebServer::port() const {
  return impl_->acceptor.local_endpoint().port();
}

void WebServer::run_on_server(std::function<void()> f) {
  net::post(impl_->io, std::move(f));
}

void WebServer::broadcast(std::string text, bool drop_latest) {
  std::vector<std::shared_ptr<WsSession>> live;
  for (auto& [id, weak] : impl_->clients)
    if (auto s = weak.lock()) live.push_back(std::move(s));
  for (auto& s : live) {
    if (drop_latest) s->drop_latest();
    s->queue(text);
  }
}

void WebServer::broadcast_latest(std::string text) {
  auto shared = std::make_shared<const std::string>(std::move(text));
  std::vector<std::shared_ptr<WsSession>> live;
  for (auto& [id, weak] : impl_->clients)
    if (auto s = weak.lock()) live.push_back(std::move(s));
  for (auto& s : live) s->queue_latest(shared);
}

void WebServer::send(std::uint64_t client, std::string text) {
  const auto it = impl_->clients.find(client);
  if (it == impl_->clients.end()) return;
  if (auto s = it->second.lock()) s->queue(std::move(text));
}

std::size_t WebServer::clients() const {
  return impl_->clients.size();
}

}  // namespace dmu::viewer
